"""A plain (non-editable) install must carry every runtime module and the generated files of every
shipped robot (docs/design.md §1: generated/<robot>/ ships as package data), and derive/ with its
templates for rrarm-derive (SymPy only as the optional extra).  Checked on the wheel that `pip` builds."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_contains_every_runtime_module_and_generated_file(tmp_path):
    # Build from a copy: an in-tree build/ folder left by an earlier build could hide a missing package.
    src = tmp_path / "src"
    for name in ("rrfiles", "rrarm", "generated", "derive"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(tmp_path), str(src)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    wheel = next(tmp_path.glob("rrarm-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    def tree(folder: Path, into: str, pattern: str = "*") -> set[str]:
        return {f"{into}/{p.relative_to(folder).as_posix()}" for p in folder.rglob(pattern)
                if p.is_file() and "__pycache__" not in p.parts}

    runtime = tree(ROOT / "rrarm", "rrarm", "*.py") | tree(ROOT / "rrfiles", "rrfiles", "*.py")   # rrfiles: shared with derive
    generated = tree(ROOT / "generated", "rrarm/generated")          # __init__.py and every <robot>/ file
    robots = sorted(p.parent.name for p in (ROOT / "generated").glob("*/manifest.json"))
    assert {"rr", "rr_standard", "planar3", "rp"} <= set(robots), robots
    for robot in robots:                                               # each robot's folder is complete
        assert {f"rrarm/generated/{robot}/{name}" for name in ("manifest.json", "description.yaml")} <= generated
    derive = tree(ROOT / "derive", "derive")                           # *.py, certificates/*.py, templates/*
    assert "derive/templates/rrarm_module.c" in derive and "derive/cli.py" in derive
    missing = sorted((runtime | generated | derive) - names)
    assert not missing, f"missing from the wheel: {missing}"
    assert not any(n.startswith("generated/") for n in names), "generated/ ships inside rrarm/ (rrarm.generated)"
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "rrarm-sim = rrarm.cli.sim:main" in text and "rrarm-verify = rrarm.cli.verify:main" in text
    assert "rrarm-derive = derive.cli:main" in text
    # derive/ ships for rrarm-derive, but SymPy stays an optional extra: the runtime never needs it.
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    sympy = [line for line in metadata.splitlines() if line.startswith("Requires-Dist: sympy")]
    assert sympy and all("extra ==" in line for line in sympy), sympy
