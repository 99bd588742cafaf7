"""One entry per plant and per reference a scenario can name: the class, its scenario spec (a
pydantic model with `type: Literal[...]` and ``build(...)``), and the properties the scenario
layer's compatibility checks read.  A plant's entry is keyed by its KIND (`spec.kind`; plant
type `rr_arm` is the kind `arm` for robot rr), which the controllers' entries
(rrarm.control.registry) name in their `plants`.  The scenario layer builds its discriminated
unions from these entries; a new plant or reference is one module that registers itself."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlantEntry:
    name: str                  # the kind
    plant_class: type
    spec: type                 # spec.build(robot) -> plant
    types: tuple = ()          # the scenario's `type:` values (default: the kind)
    task: bool = False         # only task-space controllers run on it (mass_spring, arm_wall)
    payload: bool = False      # payload events apply (an arm)
    example: object = None     # (n) -> spec fields besides type, a valid plant (tests/test_conformance.py)

    def __post_init__(self):
        if not self.types:
            object.__setattr__(self, "types", (self.name,))


@dataclass(frozen=True)
class ReferenceEntry:
    name: str                  # the scenario's `type:`
    reference_class: type
    spec: type                 # spec.build() -> reference
    task: bool = False         # a task-space reference (circle, force_profile)
    tags: tuple = ()           # `type:` tags of nested discriminated unions (force segments)
    example: object = None     # (n, plant_kind) -> spec fields besides type (tests/test_conformance.py)


PLANTS: dict[str, PlantEntry] = {}
REFERENCES: dict[str, ReferenceEntry] = {}
_version = [0]


def register_plant(entry: PlantEntry) -> PlantEntry:
    PLANTS[entry.name] = entry
    _version[0] += 1
    return entry


def register_reference(entry: ReferenceEntry) -> ReferenceEntry:
    REFERENCES[entry.name] = entry
    _version[0] += 1
    return entry


def unregister(name: str) -> None:
    PLANTS.pop(name, None)
    REFERENCES.pop(name, None)
    _version[0] += 1


def version() -> int:
    return _version[0]


def plants() -> dict[str, PlantEntry]:
    import rrarm.sim.plants  # noqa: F401  (registers the built-in plants)
    return PLANTS


def references() -> dict[str, ReferenceEntry]:
    import rrarm.sim.reference_specs  # noqa: F401  (registers the built-in references)
    return REFERENCES
