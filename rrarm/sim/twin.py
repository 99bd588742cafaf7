"""Symbolic twins of controllers and references, and the structure key of a closed loop
(docs/design.md §5).

The closed loop is compiled once per *structure*; every number is an input.  ``describe(obj)``
walks a frozen dataclass and returns (key, values): ``key`` says what decides the expression
graph (class names, ints, strings, booleans, None-vs-value, shapes, which robot), ``values``
the numbers in walk order.  ``twin(obj, w)`` walks the same way and returns a copy whose numbers
are slices of the CasADi column ``w`` (built with object.__new__: ``__post_init__`` checked the
numeric original and would refuse symbols).  Two objects with equal keys give the same law of w.

What is a number of a class that opts in (``parametric = True``, rrarm.control.base.as_ca):
- a float field (a Python int stays structural, like a joint count or an elbow branch);
- a float ndarray: 1-D dense; 2-D diagonal (zeros off the diagonal: the pattern is in the key and
  the law keeps its sparse products) or dense;
- the entries of tuples, lists and dict values, recursively;
- a belief Robot (or ArmParameters, the rr arm): its parameter vector p, the robot's identity in
  the key (name and the digest of its manifest, which lists the hash of every generated file);
- the ``derived_inputs`` of the class: cached properties computed from the numbers by NumPy or
  SciPy (LinearMRAC's P b), evaluated on the original and passed in as numbers of their own.
A dataclass that does not opt in is a constant of the graph: all its numbers go into the key
exactly (float.hex), so a different value is a different structure -- never a wrong reuse.  A
value the walk cannot describe exactly (an object that is not a dataclass) raises Unkeyable:
such a loop is not kept in the process's cache; its library is found on disk by the hash of its
generated C (the key loops had before structures had keys).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import numbers
import sys
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from rrarm.control.base import SymbolicRobot


class Unkeyable(TypeError):
    """A value whose content the structure key cannot state exactly."""


@lru_cache(maxsize=64)
def robot_digest(folder) -> str:
    """sha256 of a robot's verified manifest (its file hashes, input hash, parameter names)."""
    from rrarm.model.generated import manifest
    return hashlib.sha256(json.dumps(manifest(folder), sort_keys=True).encode()).hexdigest()


def _as_robot(v):
    """The Robot a belief stands for, or None when v is not a robot model."""
    from rrarm.model.arm import ArmParameters, as_robot
    from rrarm.model.robot import Robot
    if isinstance(v, Robot):
        return v
    if isinstance(v, ArmParameters):
        return as_robot(v)
    return None


def robot_key(robot) -> tuple:
    return ("robot", robot.name, robot_digest(robot.folder))


class _Walk:
    """One walk: describe (symbols None: collect the numbers) or twin (take them from symbols)."""

    def __init__(self, symbols=None):
        self.symbols, self.k, self.values, self.modules = symbols, 0, [], set()
        self.constants = False          # a non-parametric dataclass met: its numbers are in the key

    # -- leaves ----------------------------------------------------------------------------------
    def _take(self, values: np.ndarray):
        if self.symbols is None:
            self.values.append(values)
            return None
        n = values.size
        out = self.symbols[self.k:self.k + n]
        self.k += n
        return out

    def scalar(self, v):
        s = self._take(np.array([float(v)]))
        return v if s is None else s

    def array(self, a: np.ndarray):
        a = np.asarray(a, dtype=float)
        if a.ndim == 2 and a.shape[0] == a.shape[1] and not np.any(a - np.diag(np.diag(a))):
            key, s = ("diag", a.shape), self._take(np.diag(a).copy())
            return key, (a if s is None else ca.SX(ca.Sparsity.diag(a.shape[0]), s))
        key = ("dense", a.shape)
        s = self._take(a.flatten(order="F"))      # CasADi is column-major
        if s is None:
            return key, a
        return key, (s if a.ndim <= 1 else ca.reshape(s, *a.shape))

    # -- the walk ----------------------------------------------------------------------------------
    def node(self, v):
        """(key, replacement) of a value inside a parametric object."""
        if v is None or isinstance(v, (str, bool, np.bool_)):
            return ("=", repr(v)), v
        if isinstance(v, numbers.Integral):
            return ("int", int(v)), v
        if isinstance(v, (float, np.floating)):
            return ("f",), self.scalar(v)
        if isinstance(v, np.ndarray):
            if v.dtype.kind not in "fiu":
                raise Unkeyable(f"an array of dtype {v.dtype}")
            key, out = self.array(v)
            return ("a", *key), out
        if isinstance(v, (tuple, list)):
            parts = [self.node(x) for x in v]
            return (type(v).__name__, tuple(k for k, _ in parts)), type(v)(x for _, x in parts)
        if isinstance(v, dict):
            parts = [(k, self.node(x)) for k, x in v.items()]
            return ("dict", tuple((exact(k), kk) for k, (kk, _) in parts)), {k: x for k, (_, x) in parts}
        robot = _as_robot(v)
        if robot is not None:
            self._module(type(v))
            s = self._take(np.asarray(robot.p, float))
            return (type(v).__name__, *robot_key(robot)), (v if s is None else SymbolicRobot(robot, s))
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            self._module(type(v))
            if not getattr(type(v), "parametric", False):
                self.constants = True
                return ("const", exact(v)), v
            return self.dataclass(v)
        raise Unkeyable(f"a {type(v).__name__}")

    def dataclass(self, v):
        cls = type(v)
        keys, out = [], {}
        for f in dataclasses.fields(v):
            key, out[f.name] = self.node(getattr(v, f.name))
            keys.append((f.name, key))
        derived = {}
        for name in getattr(cls, "derived_inputs", ()):
            key, derived[name] = self.node(getattr(v, name))
            keys.append((name, key))
        if self.symbols is None:
            return (qualname(cls), tuple(keys)), v
        twin = object.__new__(cls)
        for name, value in out.items():
            object.__setattr__(twin, name, value)
        twin.__dict__.update(derived)          # shadows the cached properties of the numbers
        return (qualname(cls), tuple(keys)), twin

    def _module(self, cls) -> None:
        for c in cls.__mro__:
            self.modules.add(c.__module__)


def qualname(cls) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def exact(v):
    """A key stating v's whole content exactly (floats by float.hex, arrays by their bytes)."""
    if v is None or isinstance(v, (str, bool, np.bool_)):
        return repr(v)
    if isinstance(v, numbers.Integral):
        return ("int", int(v))
    if isinstance(v, (float, np.floating)):
        return float(v).hex()
    if isinstance(v, np.ndarray):
        if v.dtype.kind not in "fiub":
            raise Unkeyable(f"an array of dtype {v.dtype}")
        a = np.ascontiguousarray(v)
        return ("ndarray", a.dtype.str, a.shape, hashlib.sha256(a.tobytes()).hexdigest())
    if isinstance(v, (tuple, list)):
        return (type(v).__name__, tuple(exact(x) for x in v))
    if isinstance(v, dict):
        return ("dict", tuple((exact(k), exact(x)) for k, x in v.items()))
    robot = _as_robot(v)
    if robot is not None:
        return (type(v).__name__, *robot_key(robot), exact(np.asarray(robot.p, float)))
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return (qualname(type(v)), tuple((f.name, exact(getattr(v, f.name))) for f in dataclasses.fields(v)))
    raise Unkeyable(f"a {type(v).__name__}")


def describe(obj) -> tuple:
    """(key, w, modules, constants): the structure key of obj, its numbers as one float vector
    (the twin's input), the modules its classes come from (their code is part of the cache key),
    and whether some of its numbers are constants in the key (a part that is not parametric)."""
    walk = _Walk()
    key, _ = walk.node(obj)
    w = np.concatenate(walk.values) if walk.values else np.zeros(0)
    return key, w, walk.modules, walk.constants


def twin(obj, w):
    """obj with its numbers replaced by consecutive entries of the CasADi column w."""
    walk = _Walk(w)
    _, out = walk.node(obj)
    if walk.k != w.shape[0]:
        raise ValueError(f"twin took {walk.k} of {w.shape[0]} symbols")
    return out


def describe_exact(obj) -> tuple:
    """The key of obj as a constant of the graph (no twin: the fallback), with its modules."""
    walk = _Walk()
    walk._module(type(obj))
    return ("const", exact(obj)), np.zeros(0), walk.modules, True


# -- plants ----------------------------------------------------------------------------------------
def plant_key(plant) -> tuple:
    """(key, modules) of a plant: its class and every field but those its registry entry declares
    as inputs through z0 and p (rrarm.sim.registry.PlantEntry.inputs); a belief Robot among p only
    by its robot's identity (its numbers are p).  A plant no entry declares is in the key whole."""
    from rrarm.sim.registry import plant_entry_of
    cls = type(plant)
    walk = _Walk()
    walk._module(cls)
    if not dataclasses.is_dataclass(plant):
        raise Unkeyable(f"a plant {cls.__name__}")
    entry = plant_entry_of(plant)
    inputs = entry.inputs if entry is not None else None
    parts = []
    for f in dataclasses.fields(plant):
        value = getattr(plant, f.name)
        if inputs is not None and f.name in inputs.z0:
            continue
        if inputs is not None and f.name in inputs.p:
            robot = _as_robot(value)
            if robot is not None:
                parts.append((f.name, robot_key(robot)))
            continue
        parts.append((f.name, exact(value)))
    return (qualname(cls), tuple(parts)), walk.modules


LAYERS = ("model", "control", "sim")       # what a closed loop is built from (docs/design.md §1)


@lru_cache(maxsize=1)
def code_digest() -> str:
    """sha256 over the source of every module of rrarm's model, control and sim layers, as this
    process found them: a law, a helper it calls or the loop's own code changed, and every
    structure's key changes with it (a library built from other code is never loaded)."""
    root = Path(__file__).resolve().parent.parent          # the rrarm package
    h = hashlib.sha256()
    for layer in LAYERS:
        for path in sorted((root / layer).glob("*.py")):
            h.update(f"{layer}/{path.name}\0".encode())
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def outside_layers(modules) -> list:
    """The modules of a structure's classes that code_digest() does not cover (a user's law)."""
    return sorted(m for m in modules if not any(m == f"rrarm.{layer}" or m.startswith(f"rrarm.{layer}.")
                                                for layer in LAYERS))


@lru_cache(maxsize=None)
def module_digest(name: str) -> str:
    """sha256 of a module's source file as loaded in this process ('' for a module without one)."""
    mod = sys.modules.get(name)
    path = getattr(mod, "__file__", None)
    if not path or not path.endswith(".py"):
        return ""
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()
