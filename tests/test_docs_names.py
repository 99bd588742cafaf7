"""Every dotted ``rrarm.`` name that the project's text cites exists: README.md, docs/*.md, the code,
comments and docstrings of rrarm/ and derive/, and the certificates derive writes
(generated/*/certificates.json).  A name resolves when its longest importable prefix is a module and
the rest are attributes of it (a module, class, function, constant, or a field of a dataclass or a
pydantic model).  A name that does not exist is listed with the file and line that cite it."""
from __future__ import annotations

import dataclasses
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NAME = re.compile(r"(?<![\w.])rrarm(?:\.[A-Za-z_]\w*)+")


def cited_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for package in ("rrarm", "derive"):
        files += sorted(p for p in (ROOT / package).rglob("*.py") if "__pycache__" not in p.parts)
    return files + sorted((ROOT / "generated").glob("*/certificates.json"))


def citations(files) -> dict[str, list[str]]:
    """{dotted name: ['file:line', ...]} of every rrarm. name in the files."""
    out: dict[str, list[str]] = {}
    for path in files:
        where = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        for k, line in enumerate(path.read_text().splitlines(), 1):
            for name in NAME.findall(line):
                out.setdefault(name, []).append(f"{where}:{k}")
    return out


def _has_attribute(obj, attr: str):
    """(found, value) of obj.attr, where a dataclass or pydantic field counts as an attribute."""
    if hasattr(obj, attr):
        return True, getattr(obj, attr)
    if isinstance(obj, type):
        if dataclasses.is_dataclass(obj) and attr in {f.name for f in dataclasses.fields(obj)}:
            return True, None
        if attr in getattr(obj, "model_fields", {}):
            return True, None
    return False, None


def resolves(name: str) -> bool:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        module_name = ".".join(parts[:k])
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name is not None and not module_name.startswith(exc.name) and exc.name != module_name:
                raise                          # the module exists but one of its imports is missing
            continue
        for attr in parts[k:]:
            found, obj = _has_attribute(obj, attr)
            if not found:
                return False
        return True
    return False


CITED = citations(cited_files())


def test_the_texts_cite_names():
    # the scan finds what it should (a broken regex would pass the test below vacuously)
    assert len(CITED) > 50
    assert {"rrarm.Robot.load", "rrarm.control.pose", "rrarm.sim.limits.MAX_MEMORY_MB"} <= set(CITED)


@pytest.mark.parametrize("name", sorted(CITED))
def test_cited_name_exists(name):
    assert resolves(name), f"{name} does not exist; cited at {', '.join(CITED[name])}"


@pytest.mark.parametrize("name", ["rrarm.linear.lyapunov_P", "rrarm.linear.hybrid_error_model",
                                  "rrarm.analysis.metrics.NAME", "rrarm.control.registry.Certificate.nope",
                                  "rrarm.Robot.lod"])
def test_a_name_that_does_not_exist_is_refused(name):
    assert not resolves(name)


def test_fields_and_nested_names_resolve():
    # a dataclass field without a class attribute, a pydantic field, a method, a module of a package
    assert resolves("rrarm.control.registry.ControllerEntry.name")
    assert resolves("rrarm.control.pd.PDSpec.K_P")
    assert resolves("rrarm.control.lyapunov.lyapunov_P")
    assert resolves("rrarm.stability.linear.hybrid_error_model")


def test_citations_are_found_in_code_comments_and_json(tmp_path):
    (tmp_path / "a.py").write_text('"""See rrarm.control.pd."""\nx = 1  # rrarm.linear.lyapunov_P\n')
    (tmp_path / "c.json").write_text('{"why": "numeric, rrarm.linear.lyapunov_P"}')
    found = citations([tmp_path / "a.py", tmp_path / "c.json"])
    assert set(found) == {"rrarm.control.pd", "rrarm.linear.lyapunov_P"}
    assert len(found["rrarm.linear.lyapunov_P"]) == 2
