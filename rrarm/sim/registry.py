"""One entry per plant and per reference a scenario can name, on the one registry of
rrarm.model.registry.  Each entry declares what the rest of rrarm reads about the kind:

A plant (keyed by its KIND, `spec.kind`: plant type `rr_arm` is the kind `arm` for robot rr):
- plant_class, spec (spec.build(robot) -> plant), types (the scenario's `type:` values);
- space: "joint" (joint-space controllers act on it) or "task" (an environment in task space:
  a wall, a spring; task-space controllers act on it);
- robot: whether its dynamics are the scenario's robot (the laws that hold a belief of the robot
  need one; ControllerEntry.needs_robot);
- inputs: ``Inputs(z0=..., p=...)``, the fields that enter the closed loop only through its
  initial state z0 and its parameter vector p.  The structure key of a loop (rrarm.sim.twin)
  leaves them out; every other field is in the key exactly.  A belief Robot among p stays in the
  key by its identity (name, manifest digest), its numbers being p;
- payload: whether payload events apply.

A reference:
- reference_class, spec (spec.build() -> reference), tags (of nested unions);
- space: "joint" or "task": who may consume it (ControllerEntry.space);
- signals: what signals(t) gives, e.g. ("q_d", "qd_d", "qdd_d"); a controller tracks it when it
  gives every signal the controller consumes;
- bounded: ``Bound(expression)``, sup over all t of |signal| per signal, from the reference's
  fields: what rrarm-verify may assume of it; None: not bounded (a chirp), so not certified.

The scenario layer builds its discriminated unions from these entries; a new plant or reference
is one module that registers itself (docs/design.md §5).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, ClassVar

import numpy as np

from rrarm.model import expressions
from rrarm.model.registry import SPACES, Entry, Registry, boolean, choices, required


@dataclass(frozen=True)
class Inputs:
    """The fields of a plant that reach the closed loop only through z0 and p (PlantEntry.inputs)."""

    z0: tuple = ()           # build initial_state() only (q0, qd0, ...)
    p: tuple = ()            # build parameter_vector() only: dynamics(x, tau, p) reads p, not the field

    @property
    def fields(self) -> tuple:
        return (*self.z0, *self.p)


@dataclass(frozen=True)
class PlantEntry(Entry):
    what: ClassVar[str] = "plant"
    plant_class: type = required("the plant's class")
    spec: type = required("the pydantic scenario spec, with build(robot) -> plant")
    space: str = required("'joint': joint-space controllers act on it; 'task': an environment in task space")
    robot: bool = required("True when its dynamics are the scenario's robot (laws holding a belief of it need one)")
    inputs: Inputs = required("Inputs(z0=..., p=...): the fields that enter the loop only through its initial "
                              "state z0 and its parameter vector p (the structure key leaves them out)")
    payload: bool = False      # payload events apply (an arm)
    types: tuple = ()          # the scenario's `type:` values (default: the kind)
    example: Callable | None = None   # (n) -> spec fields besides type, a valid plant (tests/test_conformance.py)

    def validate(self) -> None:
        choices(self, "space", SPACES)
        boolean(self, "robot")
        boolean(self, "payload")
        if not isinstance(self.inputs, Inputs):
            raise self.error("inputs", f"must be Inputs(z0=..., p=...), got {self.inputs!r}")
        if not dataclasses.is_dataclass(self.plant_class):
            raise self.error("plant_class", f"must be a dataclass (its fields make the structure key), "
                                            f"got {self.plant_class!r}")
        known = {f.name for f in dataclasses.fields(self.plant_class)}
        unknown = [k for k in self.inputs.fields if k not in known]
        if unknown:
            raise self.error("inputs", f"names {', '.join(unknown)}, not a field of {self.plant_class.__name__} "
                                       f"(fields: {', '.join(sorted(known))})")
        if not self.types:
            object.__setattr__(self, "types", (self.name,))


@dataclass(frozen=True)
class Bound:
    """sup over t of |signal(t)| for each signal of `of` (default: all the reference's signals), as
    an expression of the reference's fields (rrarm.model.expressions): a tuple of one bound per
    signal, each a number or one per entry of the signal; a single expression for one signal."""

    expression: str
    of: tuple = ()

    def __post_init__(self):
        expressions.parse(self.expression)          # ValueError now, not when verify reads it

    def evaluate(self, reference, signals: tuple) -> dict:
        """{signal: bound (float array)} on a built reference."""
        of = self.of or signals
        value = np.asarray(expressions.evaluate(self.expression, expressions.Fields(reference)), float)
        rows = [value] if len(of) == 1 else list(value)
        if len(rows) != len(of):
            raise ValueError(f"the bound {self.expression!r} gives {len(rows)} values for the {len(of)} signals "
                             f"{', '.join(of)}")
        return {name: np.atleast_1d(row) for name, row in zip(of, rows)}


@dataclass(frozen=True)
class ReferenceEntry(Entry):
    what: ClassVar[str] = "reference"
    reference_class: type = required("the reference's class")
    spec: type = required("the pydantic scenario spec, with build() -> reference")
    space: str = required("'joint' or 'task': who may consume it")
    signals: tuple = required("the signals its signals(t) gives, e.g. ('q_d', 'qd_d', 'qdd_d')")
    bounded: object = required("Bound(expression): what rrarm-verify may assume of its signals; None: not "
                               "bounded, not certified")
    tags: tuple = ()           # `type:` tags of nested discriminated unions (force segments)
    example: Callable | None = None   # (n, plant entry) -> spec fields besides type (tests/test_conformance.py)

    def validate(self) -> None:
        choices(self, "space", SPACES)
        if not self.signals or not all(isinstance(s, str) for s in self.signals):
            raise self.error("signals", f"must be a non-empty tuple of signal names, got {self.signals!r}")
        if self.bounded is not None:
            if not isinstance(self.bounded, Bound):
                raise self.error("bounded", f"must be a Bound or None, got {self.bounded!r}")
            extra = [s for s in self.bounded.of if s not in self.signals]
            if extra:
                raise self.error("bounded", f"bounds {', '.join(extra)}, not one of its signals")

    def bounds(self, reference) -> dict | None:
        """{signal: sup |signal|} of a built reference, None when it declares no bound."""
        return None if self.bounded is None else self.bounded.evaluate(reference, self.signals)


PLANTS: Registry[PlantEntry] = Registry(PlantEntry, builtins="rrarm.sim.plants")
REFERENCES: Registry[ReferenceEntry] = Registry(ReferenceEntry, builtins="rrarm.sim.reference_specs")


def register_plant(entry: PlantEntry) -> PlantEntry:
    return PLANTS.register(entry)


def register_reference(entry: ReferenceEntry) -> ReferenceEntry:
    return REFERENCES.register(entry)


def unregister(name: str) -> None:
    PLANTS.unregister(name)
    REFERENCES.unregister(name)


def version() -> int:
    return PLANTS.version + REFERENCES.version


def plants() -> dict[str, PlantEntry]:
    return PLANTS.all()


def references() -> dict[str, ReferenceEntry]:
    return REFERENCES.all()


def plant_entry_of(plant) -> PlantEntry | None:
    """The entry of a built plant (by its class exactly), None for a plant no entry declares."""
    return next((e for e in plants().values() if type(plant) is e.plant_class), None)
