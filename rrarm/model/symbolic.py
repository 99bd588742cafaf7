"""The generated Functions as CasADi building blocks for symbolic closed loops.

``functions(robot).Y(q, qd, qrd, qrdd, p)`` on SX arguments gives the regressor's expression in
the caller's graph, in one of two forms (docs/design.md §5, "Compiled code"):

- small functions (their C under INLINE_BYTES: every function of the planar robots) are inlined:
  the serialized SX Function's expression joins the graph, where it shares subexpressions with
  the rest of the law (sin q, cos q) -- the fastest code, and cheap to compile;
- larger ones (a spatial arm's dynamics, regressor, Coriolis matrix) are a *call*: an SX call
  node of the function compiled once per robot (rrarm.model.compiled), so that a closed loop's C
  holds a call instead of a copy of thousands of operations in every RK4 stage -- compiled in a
  second or two instead of tens of seconds, and running as fast.

Without a C compiler (or with RRARM_NO_COMPILE=1) every function is inlined, as the uncompiled
closed loop needs.  Numbers (DM, numpy) work in both forms: a call evaluates the compiled code.

``recording()`` lists the functions a graph uses without compiling them (they are handed out
inlined meanwhile); ``prepare(used)`` then compiles those that will be calls, in parallel.
"""
from __future__ import annotations

import os
import threading
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import casadi as ca

from rrarm.model.ccompile import CompilerError, warn_no_compiler
from rrarm.model.generated import DEFAULT_ROBOT, load_function, manifest, robot_folder

INLINE_BYTES = 20_000             # C of a function's unit below which it is inlined (planar rr: 2-5 kB)
NO_COMPILE_ENV = "RRARM_NO_COMPILE"     # rrarm.model.native: the same switch


class RobotFunctions:
    """A robot's generated functions by their short names (``.H``, ``.Y``, ...), each resolved on
    first use to its inlined SX Function or a call of its compiled code."""

    def __init__(self, folder: Path):
        info = manifest(folder)
        self._folder, self._prefix, self._names = folder, info["prefix"], frozenset(info["functions"])

    def __getattr__(self, short: str):
        full = self._prefix + short
        if short.startswith("_") or full not in self._names:
            raise AttributeError(f"no generated function {full}")
        if _recorder.used is not None:
            _recorder.used.add((self._folder, full))
            return _inline(self._folder, full)
        f = _resolve(self._folder, full)
        setattr(self, short, f)            # the next access is an attribute look-up
        return f

    def is_call(self, short: str) -> bool:
        """Whether ``short`` enters a graph as a call of compiled code (else inlined)."""
        return _is_call(self._folder, self._prefix + short)


def functions(robot=DEFAULT_ROBOT) -> RobotFunctions:
    """rrarm_rr_H(q, p), rrarm_rr_Y(q, qd, qrd, qrdd, p), ... by their short names: functions().H.
    Within recording(): a fresh set that inlines every function (not the shared one, whose
    functions already resolved to calls stay calls)."""
    if _recorder.used is not None:
        return RobotFunctions(robot_folder(robot))
    return _functions(robot_folder(robot))


@lru_cache(maxsize=None)
def _functions(folder: Path) -> RobotFunctions:
    return RobotFunctions(folder)


def _clear() -> None:
    _functions.cache_clear()
    _inline.cache_clear()


functions.cache_clear = _clear            # tests switch backends between calls


@lru_cache(maxsize=None)
def _inline(folder: Path, full: str) -> ca.Function:
    return load_function(full, folder)


def _big(folder: Path, full: str) -> bool:
    from rrarm.model import compiled
    unit = compiled.unit_of(folder, full)
    return unit == compiled.WHOLE or len(compiled._units(folder)[0][unit]) > INLINE_BYTES


def _calls_possible() -> bool:
    return not os.environ.get(NO_COMPILE_ENV)


def _is_call(folder: Path, full: str) -> bool:
    return _calls_possible() and _big(folder, full)


def _resolve(folder: Path, full: str) -> ca.Function:
    if not _is_call(folder, full):
        return _inline(folder, full)
    from rrarm.model import compiled
    try:
        lib = compiled.libraries(folder, [full])[full]
    except (CompilerError, OSError) as exc:
        warn_no_compiler(str(exc).splitlines()[0])
        return _inline(folder, full)
    _calls[full] = folder
    return ca.external(full, str(lib))


_calls: dict = {}                  # full name of a function handed out as a call -> its robot folder


def calls_in(functions_) -> dict:
    """{robot folder: [full names]} of the compiled robot functions that the CasADi Functions
    ``functions_`` call (through any depth of nesting): what their generated C must be linked with."""
    found, seen, todo = {}, set(), list(functions_)
    while todo:
        f = todo.pop()
        for name in f.get_function():
            if name in seen:
                continue
            seen.add(name)
            g = f.get_function(name)
            if g.class_name() == "External" and name in _calls:
                found.setdefault(_calls[name], []).append(name)
            else:
                todo.append(g)
    return {folder: sorted(names) for folder, names in found.items()}


# -- which functions a graph uses ---------------------------------------------------------------------
class _Recorder(threading.local):
    used: set | None = None


_recorder = _Recorder()


@contextmanager
def recording():
    """Within: every function handed out is inlined and its (folder, name) added to the yielded set
    (rrarm-export builds its self-contained step so)."""
    before, _recorder.used = _recorder.used, set()
    try:
        yield _recorder.used
    finally:
        _recorder.used = before


def prepare(used) -> None:
    """Compile (in parallel, per robot) the functions of ``used`` that enter graphs as calls, so
    that building the graph then finds them compiled.  Without a compiler: nothing (they inline)."""
    from rrarm.model import compiled
    by_folder: dict = {}
    for folder, full in used:
        if _is_call(folder, full):
            by_folder.setdefault(folder, []).append(full)
    for folder, names in sorted(by_folder.items()):
        try:
            compiled.libraries(folder, names)
        except (CompilerError, OSError):
            pass                           # each function reports it (and inlines) when resolved
