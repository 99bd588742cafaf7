"""One entry per controller a scenario can name (`controller: {type: NAME}`), on the one registry
of rrarm.model.registry.  The entry declares everything the rest of rrarm reads about the kind:

- law_class, spec: what spec.build(plant, robot) returns, and the pydantic spec (`type: Literal[NAME]`);
  `plant` is the plant's entry (rrarm.sim.registry.PlantEntry: its space, whether it is the robot);
- space: "joint" or "task", the coordinates of the law (a task-space law runs only on robots with
  square task coordinates, refuse_on);
- consumes: the reference signals the law reads; it tracks every reference of its space that gives
  them all (rrarm.sim.registry.ReferenceEntry.signals);
- plant_spaces, needs_robot: the plants it acts on (PlantEntry.space, PlantEntry.robot);
- certificate: ``(controller, plant) -> Certificate`` (or one Certificate), the certificate entry
  of rrarm.stability that rrarm-verify checks, or a Certificate without a name: none;
- certified_law: the certificate's formulation in plain NumPy (module rrarm.control.certified),
  ``(controller, t, q, qd, xc, sig) -> (tau, xc_dot)``, which the conformance tests compare the
  compiled law with;
- exportable, export_note: whether rrarm-export can emit the law as standalone C, and why not.

A new controller is one module that defines its law, its spec and its NumPy law and calls
``register_controller(ControllerEntry(...))``, plus its certificate (docs/design.md §5).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

from rrarm.model.registry import SPACES, Entry, Registry, boolean, choices, required

ROLES = (None, "pid", "mrac", "hybrid")


@dataclass(frozen=True)
class Certificate:
    """Which certificate rrarm-verify checks for one built controller."""

    name: str = ""                # the certificate entry's name (rrarm.stability); "": there is none
    law: object = None            # the part whose gains the conditions read (the hybrid's MRAC law); default all
    title: str = ""               # when there is none: what the row says
    notes: tuple = ()
    event_notes: tuple = ()       # added when the scenario has payload events

    @property
    def available(self) -> bool:
        return bool(self.name)


@dataclass(frozen=True)
class ControllerEntry(Entry):
    what: ClassVar[str] = "controller"
    law_class: type = required("the class spec.build returns (ModelReference for mrac, pid, hybrid)")
    spec: type = required("the pydantic scenario spec, with type: Literal[name] and build(plant, robot)")
    space: str = required("'joint' or 'task': the coordinates of its law")
    consumes: tuple = required("the reference signals its law reads, e.g. ('q_d', 'qd_d', 'qdd_d') or ('r',)")
    plant_spaces: tuple = required("the spaces of the plants it acts on: ('joint',), ('task',) or both")
    needs_robot: bool = required("True when the plant must be the scenario's robot (the law holds a belief of it)")
    certificate: object = required("(controller, plant) -> Certificate, or a Certificate; Certificate(title=...) "
                                   "when there is none")
    certified_law: Callable = required("the certificate's formulation in NumPy, (controller, t, q, qd, xc, sig) "
                                       "-> (tau, xc_dot), for the conformance tests")
    exportable: bool = required("whether rrarm-export can emit the law as standalone C (export_note: why not)")
    export_note: str = ""                       # why the law cannot be exported (required when not exportable)
    check: Callable | None = None               # (spec, scenario, label): more checks, ValueError with the message
    examples: Callable | None = None            # (n, plant entry) -> [spec fields besides type]: valid specs on a
                                                # robot of n joints, for the conformance tests
    comparison_role: str | None = None          # its part in paper VII.C's comparison: "pid", "mrac", "hybrid"

    def validate(self) -> None:
        choices(self, "space", SPACES)
        choices(self, "comparison_role", ROLES)
        if not self.plant_spaces or not set(self.plant_spaces) <= set(SPACES):
            raise self.error("plant_spaces", f"must be a non-empty tuple of {SPACES}, got {self.plant_spaces!r}")
        if not self.consumes or not all(isinstance(s, str) for s in self.consumes):
            raise self.error("consumes", f"must be a non-empty tuple of signal names, got {self.consumes!r}")
        boolean(self, "needs_robot")
        if not (callable(self.certificate) or isinstance(self.certificate, Certificate)):
            raise self.error("certificate", f"must be a Certificate or a function, got {self.certificate!r}")
        if not callable(self.certified_law):
            raise self.error("certified_law", f"must be a function, got {self.certified_law!r}")
        boolean(self, "exportable")
        if not self.exportable and not self.export_note:
            raise self.error("export_note", "is required when exportable is False (why the law cannot be exported)")
        tag = getattr(getattr(self.spec, "model_fields", {}).get("type"), "annotation", None)
        if getattr(tag, "__args__", None) != (self.name,):
            raise self.error("spec", f"must have the field type: Literal[{self.name!r}]")

    # -- what the scenario layer and rrarm-verify ask -------------------------------------------------
    def runs_on(self, plant) -> bool:
        """Whether it acts on the plant of this entry (rrarm.sim.registry.PlantEntry)."""
        return plant.space in self.plant_spaces and (plant.robot or not self.needs_robot)

    def tracks(self, reference) -> bool:
        """Whether it reads the signals of the reference of this entry (rrarm.sim.registry.ReferenceEntry)."""
        return reference.space == self.space and set(self.consumes) <= set(reference.signals)

    def certificate_of(self, controller, plant) -> Certificate:
        return self.certificate(controller, plant) if callable(self.certificate) else self.certificate

    @property
    def model_reference(self) -> bool:
        """Driven by a command r through a reference model W_m (mrac, pid, hybrid)."""
        return "r" in self.consumes


CONTROLLERS: Registry[ControllerEntry] = Registry(ControllerEntry, builtins="rrarm.control")


def register_controller(entry: ControllerEntry) -> ControllerEntry:
    """Add (or replace) an entry; the scenario layer rebuilds its union on the next parse."""
    return CONTROLLERS.register(entry)


def unregister_controller(name: str) -> None:
    CONTROLLERS.unregister(name)


def version() -> int:
    return CONTROLLERS.version


def controllers() -> dict[str, ControllerEntry]:
    """Every registered entry, the built-in ones first (in the order of rrarm.control's imports)."""
    return CONTROLLERS.all()


def controller(name: str) -> ControllerEntry | None:
    return CONTROLLERS.get(name)


def refuse_on(robot, controller_type: str) -> str | None:
    """Why a task-space controller cannot run on `robot` (None where the robot's manifest has square
    task coordinates: the tip position for 2 joints, tip position and orientation for 3; derive/task.py)."""
    task = robot.manifest.get("task") or {"refused": "its manifest has no task coordinates"}
    if "refused" not in task:
        return None
    return f"{controller_type} needs as many task coordinates as joints: robot {robot.name}: {task['refused']}"
