"""The three packages and who may import whom (docs/design.md §1): derive/ (build time) never
imports rrarm, rrarm (run time) never imports derive, and rrfiles -- the file reading and
output-folder rules both share -- imports neither, only the standard library and PyYAML."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.test_layers import imports_of

ROOT = Path(__file__).resolve().parent.parent
ALLOWED_IN_RRFILES = {"yaml", "rrfiles", "__future__"}


def modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def top(module: str) -> str:
    return module.split(".")[0]


def offending(paths, forbidden: str) -> list:
    return [(p.relative_to(ROOT).as_posix(), line, m) for p in paths for line, m in imports_of(p) if top(m) == forbidden]


@pytest.mark.parametrize("package, forbidden", [("derive", "rrarm"), ("rrarm", "derive")])
def test_build_time_and_run_time_do_not_import_each_other(package, forbidden):
    bad = offending(modules(package), forbidden)
    assert not bad, f"{package} imports {forbidden}: {bad}"


def test_rrfiles_imports_only_the_standard_library_and_yaml():
    bad = [(p.relative_to(ROOT).as_posix(), line, m) for p in modules("rrfiles") for line, m in imports_of(p)
           if top(m) not in ALLOWED_IN_RRFILES and top(m) not in sys.stdlib_module_names]
    assert not bad, f"rrfiles imports beyond the standard library and yaml: {bad}"


def test_the_checker_sees_a_forbidden_import():
    """Broken variant: a module importing rrarm inside a function is reported (the probe lives in
    tests/, so that derive/'s hash, which generated/ records, never changes)."""
    probe = ROOT / "tests" / "__probe_forbidden__.py"
    try:
        probe.write_text("def f():\n    from rrarm.model.robot import Robot\n")
        assert ("tests/__probe_forbidden__.py", 2, "rrarm.model.robot") in offending([probe], "rrarm")
    finally:
        probe.unlink()
