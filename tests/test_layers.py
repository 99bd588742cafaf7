"""The runtime's layers (docs/design.md §1): every import inside rrarm/ -- at module level or
inside a function -- points to the same layer or one below it, and no module is over 400 lines.

    model < control < sim < identify < analysis < scenario < stability < sweep < cli

(rrarm/__init__.py and rrarm/__main__.py are the package's front door and may import any layer.)
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

RRARM = Path(__file__).resolve().parent.parent / "rrarm"
LAYERS = ["model", "control", "sim", "identify", "analysis", "scenario", "stability", "sweep", "cli"]
MAX_LINES = 400


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "rrarm" and parts[1] in LAYERS else None


def module_name(path: Path) -> str:
    rel = path.relative_to(RRARM.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text())
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((node.lineno, target))
            # "from rrarm import sim" / "from . import limits": the names may be modules
            out += [(node.lineno, f"{target}.{a.name}") for a in node.names if layer_of(f"{target}.{a.name}")]
    return out


MODULES = sorted(p for p in RRARM.rglob("*.py") if p.parent != RRARM)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(RRARM)))
def test_imports_point_down(path):
    own = layer_of(module_name(path))
    assert own is not None, f"{path} is not inside a layer package ({', '.join(LAYERS)})"
    up = [(line, target) for line, target in imports_of(path)
          if (layer_of(target) is not None and LAYERS.index(layer_of(target)) > LAYERS.index(own))
          or (target == "rrarm" and own != "cli")]        # the front door imports every layer
    assert not up, f"{path.relative_to(RRARM)} ({own}) imports upward: {up}"


@pytest.mark.parametrize("path", sorted(RRARM.rglob("*.py")), ids=lambda p: str(p.relative_to(RRARM)))
def test_module_size(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(RRARM)} has {n} lines (at most {MAX_LINES}): split it"


def test_the_checker_sees_an_upward_import(tmp_path):
    """Broken variant: a sim module importing rrarm.analysis is reported."""
    fake = RRARM / "sim" / "__probe_upward__.py"
    try:
        fake.write_text("def f():\n    from rrarm.analysis.metrics import metrics\n")
        with pytest.raises(AssertionError, match="imports upward"):
            test_imports_point_down(fake)
    finally:
        fake.unlink()


def test_only_the_front_door_sits_outside_the_layers():
    top = sorted(p.name for p in RRARM.glob("*.py"))
    assert top == ["__init__.py", "__main__.py"], top
