"""A robot's generated functions compiled one at a time, on first need, and linked where they
are called (docs/design.md §5, "Compiled code").

<prefix>dynamics.c is split into one translation unit per function (rrarm.model.csplit); each
unit is compiled once into an object file (cached under <cache>/function/<key>/, the key a hash
of the unit's text and the flags) and linked

- into a shared library of its own (<cache>/function_lib/<key>/), which an SX graph calls
  (ca.external: a call node, not an inlined copy; rrarm.model.symbolic) and the robot's CPython
  binding binds (rrarm.model.native);
- into every closed-loop library that calls it (rrarm.sim.loop_cache), so that a loop's library
  is self-contained and its own C holds the law and the integrator, not the dynamics.

A robot used through a few of its functions never compiles the others: a closed loop of a 7-joint
arm compiles its forward dynamics and its regressor, not C, Y_b or the Jacobians.  Units needed
at once are compiled in parallel, one compiler per core.  The bodies are CasADi's, byte for
byte, compiled with the flags below: the numbers are those of the whole file compiled at once.
"""
from __future__ import annotations

import hashlib
import os
from contextlib import nullcontext
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path

from rrarm.model import ccompile
from rrarm.model.csplit import UnitError, split_units
from rrarm.model.generated import manifest, robot_folder

# No -ffast-math (bit-comparable with CasADi's own evaluation; the numbers are the same at every
# -O level); the unused-* warnings are the shared preamble's sparsity patterns and helpers that a
# unit's function does not use.
FLAGS = ("-fPIC", "-Wall", "-Werror", "-Wno-unused-function", "-Wno-unused-const-variable")
# A unit of this size and more (a 6- or 7-joint arm's regressors) is compiled at -O1, a smaller
# one at -O3.  Measured by bench/opt_levels.py on the PUMA 560 and the panda (bench/RESULTS.md,
# "opt_levels"): -O1 compiled the large units in 0.4-0.6 of -O3's time (the panda's Y 1.1 s
# against 3.0 s) and they ran within -7 %..+10 % of -O3 per call (straight-line code of a few
# thousand operations: -O3's extra passes find little to do); the small units compile in a
# fraction of a second at any level and -O1 gains nothing.  (The forward dynamics of those runs,
# 97-175 kB, are 40-46 kB since the CRBA: now below the threshold.)
O1_FROM_BYTES = 64 * 1024


def unit_flags(text: str) -> tuple[str, ...]:
    """gcc's flags for one function unit of C ``text``."""
    return ("-O1" if len(text) >= O1_FROM_BYTES else "-O3", *FLAGS)
LINK_FLAGS = ("-shared",)
WHOLE = "*"                       # the unit of every function when the file does not split


def jobs() -> int:
    """Compilers run at once: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                       # not Linux
        return max(1, os.cpu_count() or 1)


@lru_cache(maxsize=None)
def _units(folder: Path) -> tuple[dict, dict]:
    """({unit: C text}, {function full name: unit}) of a robot's generated file."""
    info = manifest(folder)
    source = (folder / f"{info['prefix']}dynamics.c").read_text()
    try:
        units = split_units(source)
        owner = {name: name for name in units}
    except UnitError:
        units, owner = {WHOLE: source}, {}
    missing = [name for name in info["functions"] if name not in owner]
    if missing and WHOLE not in units:
        units, owner = {WHOLE: source}, {}       # a function the split did not find: the whole file
    return units, {name: owner.get(name, WHOLE) for name in info["functions"]}


def full_name(folder: Path, name: str) -> str:
    prefix = manifest(folder)["prefix"]
    return name if name.startswith(prefix) else prefix + name


def unit_of(robot, name: str) -> str:
    """The unit holding the generated function ``name`` (short or full)."""
    folder = robot_folder(robot)
    return _units(folder)[1][full_name(folder, name)]


def unit_key(robot, unit: str) -> str:
    """The cache key of a unit: its C text and the flags (24 hex digits)."""
    folder = robot_folder(robot)
    return _unit_key(folder, unit)


@lru_cache(maxsize=None)
def _unit_key(folder: Path, unit: str) -> str:
    text = _units(folder)[0][unit]
    return hashlib.sha256(repr(("rrarm function unit", unit_flags(text), LINK_FLAGS, text)).encode()).hexdigest()[:24]


def _file_stem(folder: Path, unit: str) -> str:
    return manifest(folder)["prefix"] + "all" if unit == WHOLE else unit


def _object(folder: Path, unit: str) -> Path:
    key, stem = _unit_key(folder, unit), _file_stem(folder, unit)
    return ccompile.cached_object("function", key, f"{stem}.o", key, written={f"{stem}.c": _units(folder)[0][unit]},
                                  flags=unit_flags(_units(folder)[0][unit]))


def _library(folder: Path, unit: str) -> Path:
    key, stem = _unit_key(folder, unit), _file_stem(folder, unit)
    found = ccompile.find_library("function_lib", key, f"lib{stem}.so", key)
    if found is not None:
        return found
    return ccompile.cached_library("function_lib", key, f"lib{stem}.so", key, objects=[_object(folder, unit)],
                                   flags=(*LINK_FLAGS, "-fPIC"))


def _present(folder: Path, unit: str, kind: str) -> bool:
    key, stem = _unit_key(folder, unit), _file_stem(folder, unit)
    name = f"{stem}.o" if kind == "function" else f"lib{stem}.so"
    return ccompile.find_library(kind, key, name, key) is not None


def _build_all(folder: Path, units: list[str], build, kind: str) -> dict:
    """{unit: build(folder, unit)}, the missing ones announced in one line and built in parallel."""
    missing = [u for u in units if not _present(folder, u, kind)]
    if missing:
        info = manifest(folder)
        names = ", ".join(sorted("all functions" if u == WHOLE else u.removeprefix(info["prefix"]) for u in missing))
        why = ccompile.reason(kind, _unit_key(folder, missing[0]))
        ccompile.announce(f"{info['robot']}'s {names}", why, sum(len(_units(folder)[0][u]) for u in missing))
    with ccompile.compiling(f"{manifest(folder)['robot']}'s functions") if missing else nullcontext():
        if len(units) > 1:
            with ThreadPoolExecutor(min(jobs(), len(units))) as pool:
                return dict(zip(units, pool.map(lambda u: build(folder, u), units)))
        return {u: build(folder, u) for u in units}


def objects(robot, names) -> list[Path]:
    """The verified object files of the units holding the functions ``names`` (built if missing,
    in parallel), for linking into a library."""
    folder = robot_folder(robot)
    units = sorted({unit_of(folder, n) for n in names})
    built = _build_all(folder, units, _object, "function")
    return [built[u] for u in units]


def libraries(robot, names) -> dict[str, Path]:
    """{full name: the verified shared library holding it} for the functions ``names`` (built if
    missing, in parallel).  Raises CompilerError when they cannot be built."""
    folder = robot_folder(robot)
    full = [full_name(folder, n) for n in names]
    units = sorted({unit_of(folder, n) for n in full})
    built = _build_all(folder, units, _library, "function_lib")
    return {n: built[unit_of(folder, n)] for n in full}
