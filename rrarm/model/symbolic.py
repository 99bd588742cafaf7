"""The generated Functions as CasADi building blocks for symbolic closed loops.

Calling a loaded SX Function on SX arguments inlines its expression, so a controller written
with these stays one flat expression graph that the simulator compiles as a whole.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace

from rrarm.model.generated import DEFAULT_ROBOT, load_function, manifest, robot_folder


def functions(robot=DEFAULT_ROBOT) -> SimpleNamespace:
    """rrarm_rr_H(q, p), rrarm_rr_Y(q, qd, qrd, qrdd, p), ... by their short names: functions().H."""
    return _functions(robot_folder(robot))


@lru_cache(maxsize=None)
def _functions(folder: Path) -> SimpleNamespace:
    info = manifest(folder)
    return SimpleNamespace(**{name.removeprefix(info["prefix"]): load_function(name, folder)
                              for name in info["functions"]})
