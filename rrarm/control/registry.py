"""One entry per controller a scenario can name (`controller: {type: NAME}`): its law class, its
scenario spec (a pydantic model with `type: Literal[NAME]` and ``build(plant_kind, robot)``), how
rrarm-verify finds its certificate, and the plant and reference KINDS it runs with (strings: the
plant and reference entries live in rrarm.sim.registry, a layer above).  The scenario layer builds
its discriminated union, its compatibility checks and its error-location tags from these entries,
and rrarm-verify dispatches on entry.certificate: a new controller is one module that defines its
law and spec and calls ``register_controller(ControllerEntry(...))``, plus its certificate.

    certificate(controller, plant_kind) -> Certificate | None
        controller: the built law with a ModelReference wrapper removed (rrarm-verify evaluates
        the reference model W_m itself).  None: the certificate of certificates.json whose
        `controller` is the entry's name, or "no certificate".
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

JOINT_REFERENCES = ("sinusoid", "setpoint", "fourier")
PULSES = ("pulses",)


@dataclass(frozen=True)
class Certificate:
    """What rrarm-verify checks for one controller."""

    name: str = ""                # certificates.json key; "" with `check` (a numeric check) or none at all
    law: object = None            # the part whose gains the conditions read (the hybrid's MRAC law); default all
    extra: tuple = ()             # verify's additional condition sets by name: "hyperstability", "hyperstability_mrac"
    check: str = ""               # verify's numeric check instead of a certificate: "linear_pid_loop"
    title: str = ""               # when there is no certificate: what the row says
    notes: tuple = ()
    event_notes: tuple = ()       # added when the scenario has payload events

    @property
    def available(self) -> bool:
        return bool(self.name or self.check)


@dataclass(frozen=True)
class ControllerEntry:
    name: str                                   # the scenario's `type:`
    law_class: type                             # what spec.build returns (ModelReference for mrac/pid/hybrid)
    spec: type                                  # the pydantic spec
    certificate: Callable | None = None         # (controller, plant_kind) -> Certificate | None
    plants: tuple = ("arm",)                    # plant kinds (rrarm.sim.registry) it runs on
    references: tuple = JOINT_REFERENCES        # reference kinds it tracks
    task: bool = False                          # task-space (operational space, force): robots with square
                                                # task coordinates only (refuse_on)
    check: Callable | None = None               # (spec, scenario, label): more checks, ValueError with the message
    certified_law: Callable | None = None       # (controller, t, q, qd, xc, signals) -> (tau, xc_dot) in NumPy:
                                                # the certificate's formulation, for the conformance test
    examples: Callable | None = None            # (n, plant_kind) -> [spec fields besides type]: valid specs on a
                                                # robot of n joints, for the conformance test (tests/test_conformance.py)

    @property
    def model_reference(self) -> bool:
        """Driven by a pulse command through a reference model W_m (mrac, pid, hybrid)."""
        return self.references == PULSES


CONTROLLERS: dict[str, ControllerEntry] = {}
_version = [0]


def register_controller(entry: ControllerEntry) -> ControllerEntry:
    """Add (or replace) an entry; the scenario layer rebuilds its union on the next parse."""
    CONTROLLERS[entry.name] = entry
    _version[0] += 1
    return entry


def unregister_controller(name: str) -> None:
    CONTROLLERS.pop(name, None)
    _version[0] += 1


def version() -> int:
    return _version[0]


def controllers() -> dict[str, ControllerEntry]:
    """Every registered entry, the built-in ones first (in the order of rrarm.control's imports)."""
    import rrarm.control  # noqa: F401  (the package registers the built-in controllers)
    return CONTROLLERS


def controller(name: str) -> ControllerEntry | None:
    return controllers().get(name)


def refuse_on(robot, controller_type: str) -> str | None:
    """Why a task-space controller cannot run on `robot` (None where the robot's manifest has square
    task coordinates: the tip position for 2 joints, tip position and orientation for 3; derive/task.py)."""
    task = robot.manifest.get("task") or {"refused": "its manifest has no task coordinates"}
    if "refused" not in task:
        return None
    return f"{controller_type} needs as many task coordinates as joints: robot {robot.name}: {task['refused']}"
