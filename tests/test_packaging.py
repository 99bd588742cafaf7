"""A plain (non-editable) install must carry every runtime module and the generated files of every
shipped robot (docs/design.md §1: generated/<robot>/ ships as package data), and derive/ with its
templates for rrarm-derive (SymPy only as the optional extra).  Checked on the wheel that `pip` builds,
from a copy of the sources that holds one robot folder more than the repository (a new robot must
ship without an edit of pyproject.toml).  The build and the editable install are quiet: setuptools
reads the robot folders and derive/templates as data, not as would-be packages it warns about."""
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parent.parent
NEW_ROBOT = "zz_new_robot"          # a robot folder pyproject.toml has never heard of
# What setuptools says when a data folder looks like a package it was not told about (once per
# robot folder and for derive/templates), and the class of warning it says it with.
PACKAGING_WARNINGS = ("absent from the `packages` configuration", "SetuptoolsDeprecationWarning",
                      "Package would be ignored")


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    # Build from a copy: an in-tree build/ folder left by an earlier build could hide a missing package.
    src = tmp_path_factory.mktemp("packaging") / "src"
    for name in ("rrfiles", "rrarm", "generated", "derive"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "generated" / "rr", src / "generated" / NEW_ROBOT)
    return src


@pytest.fixture(scope="module")
def built(source) -> tuple[Path, str]:
    """(the wheel, what pip printed while building it)."""
    out = source.parent / "wheel"
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                           "-w", str(out), str(source)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return next(out.glob("rrarm-*.whl")), proc.stdout + proc.stderr


def _packaging_warnings(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if any(w in line for w in PACKAGING_WARNINGS)]


def test_wheel_build_emits_no_packaging_warning(built):
    _, output = built
    assert "Building wheel" in output or "Saved" in output, output      # the output is pip's, not empty
    assert not _packaging_warnings(output), _packaging_warnings(output)[:5]


def test_packaging_warning_is_recognised_on_the_old_configuration(source, tmp_path):
    # Broken variant: with setuptools' default include-package-data, the same sources warn once
    # per robot folder -- so the test above would see the warnings if they came back.
    src = tmp_path / "src"
    shutil.copytree(source, src)
    config = (src / "pyproject.toml").read_text()
    assert "include-package-data = false" in config
    (src / "pyproject.toml").write_text(config.replace("include-package-data = false", "include-package-data = true"))
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                           "-w", str(tmp_path / "wheel"), str(src)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    warned = " ".join(_packaging_warnings(proc.stdout + proc.stderr))
    assert f"rrarm.generated.{NEW_ROBOT}" in warned and "derive.templates" in warned, warned[:500]


def test_editable_build_emits_no_packaging_warning(source, tmp_path):
    # The hook `pip install -e` calls (PEP 660), run directly so that nothing is installed.
    code = ("import sys; from setuptools import build_meta; "
            "print(build_meta.build_editable(sys.argv[1]))")
    proc = subprocess.run([sys.executable, "-W", "default", "-c", code, str(tmp_path)], cwd=source,
                          capture_output=True, text=True, env={**os.environ, "PYTHONWARNINGS": "default"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / proc.stdout.split()[-1]).is_file(), proc.stdout
    assert not _packaging_warnings(proc.stdout + proc.stderr), _packaging_warnings(proc.stdout + proc.stderr)[:5]


def test_wheel_contains_every_runtime_module_and_generated_file(built, source):
    wheel, _ = built
    names = set(zipfile.ZipFile(wheel).namelist())
    def tree(folder: Path, into: str, pattern: str = "*") -> set[str]:
        return {f"{into}/{p.relative_to(folder).as_posix()}" for p in folder.rglob(pattern)
                if p.is_file() and "__pycache__" not in p.parts}

    runtime = tree(source / "rrarm", "rrarm", "*.py") | tree(source / "rrfiles", "rrfiles", "*.py")   # rrfiles: shared with derive
    generated = tree(source / "generated", "rrarm/generated")        # __init__.py and every <robot>/ file
    robots = sorted(p.parent.name for p in (source / "generated").glob("*/manifest.json"))
    assert {"rr", "rr_standard", "planar3", "rp", NEW_ROBOT} <= set(robots), robots
    for robot in robots:                                               # each robot's folder is complete
        assert {f"rrarm/generated/{robot}/{name}" for name in ("manifest.json", "description.yaml")} <= generated
    derive = tree(source / "derive", "derive")                         # *.py, certificates/*.py, templates/*
    assert "derive/templates/rrarm_module.c" in derive and "derive/cli.py" in derive
    missing = sorted((runtime | generated | derive) - names)
    assert not missing, f"missing from the wheel: {missing}"
    assert not any(n.startswith("generated/") for n in names), "generated/ ships inside rrarm/ (rrarm.generated)"
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "rrarm-sim = rrarm.cli.sim:command" in text and "rrarm-verify = rrarm.cli.verify:main" in text
    assert "rrarm-derive = derive.cli:main" in text
    # derive/ ships for rrarm-derive, but SymPy stays an optional extra: the runtime never needs it.
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    sympy = [line for line in metadata.splitlines() if line.startswith("Requires-Dist: sympy")]
    assert sympy and all("extra ==" in line for line in sympy), sympy
