"""How the specs (of controllers, plants and references, in the layers that define them) see the
scenario's robot.

parse_scenario (rrarm.scenario.schema) resolves the scenario's `robot:` key once and passes the
Robot -- its nominal parameters, the manifest's defaults -- to every field validator in the
validation context, so that a gain, an initial state or a parameter name is checked against the
robot where it is written (controller.K_D, plant.q0, plant.params.m4)."""
from __future__ import annotations

from functools import lru_cache

DEFAULT = "rr"


@lru_cache(maxsize=64)
def load_cached(ref):
    """The Robot (nominal parameters) of a robot reference: a rrarm.model.locate.RobotRef, or None
    for the shipped default rr."""
    from rrarm.model.robot import Robot
    return Robot.load(ref)


def robot_of(info):
    """The scenario's robot from a validator's ValidationInfo (rr when validated without one)."""
    robot = (getattr(info, "context", None) or {}).get("robot")
    return robot if robot is not None else load_cached(None)


def default_robot():
    return load_cached(None)


def check_params(value: dict | None, robot) -> dict:
    """Parameter overrides by robot.parameter_names: an unknown key, or a value the robot refuses
    (a non-positive mass, a link whose inertia no rigid body has: rrarm.model.physical), is a
    one-line ValueError ('link 6 (Ixx6 ... Izz6): inertia not positive semi-definite ...')."""
    from rrarm.model.physical import PhysicalParameterError
    known = robot.parameter_names
    for key in value or {}:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}' of robot {robot.name} (known: {' '.join(known)})")
    try:
        robot.with_parameters(**(value or {}))
    except PhysicalParameterError as exc:
        raise ValueError(exc.problem) from None
    return value


def belief(robot, overrides: dict | None):
    """A robot with parameter overrides of its defaults: a plant's truth, or a controller's belief
    (a separate object: the two never share a parameter vector)."""
    return _load_with(getattr(robot, "ref", robot.folder), tuple(sorted((overrides or {}).items())))


@lru_cache(maxsize=256)
def _load_with(ref, items: tuple):
    from rrarm.model.robot import Robot
    return Robot.load(ref, **dict(items))


def vector(name: str, value, n: int, robot) -> tuple | None:
    """A per-joint list of n numbers (None stays None)."""
    if value is None:
        return None
    if len(value) != n:
        raise ValueError(f"must have {n} entries (one per joint of robot {robot.name}), got {len(value)}")
    return tuple(value)


def rr_params(value: dict | None):
    """The paper's arm's parameters (operational-space and force control, rr only)."""
    from rrarm.model.arm import ArmParameters
    known = ArmParameters.names()
    for key in value or {}:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}' (known: {' '.join(known)})")
    return ArmParameters(**(value or {}))
