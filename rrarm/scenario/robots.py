"""The robot of a scenario (its top-level `robot:` key) and how the specs see it.

parse_scenario resolves the key once (a shipped name, a generated folder, or a description
derived by rrarm-derive; a relative path is taken from the scenario file's folder first) and
passes the Robot -- its nominal parameters, the manifest's defaults -- to every field validator in
the validation context, so that a gain, an initial state or a parameter name is checked against
the robot where it is written (controller.K_D, plant.q0, plant.params.m4)."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

DEFAULT = "rr"


@lru_cache(maxsize=64)
def _load(key: str):
    from rrarm.model.robot import Robot
    return Robot.load(key)


def load_robot(value: str, source: str | None = None):
    """The Robot of a scenario's `robot:` value; ValueError (one line) when there is none."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a robot name or a path, got {value!r}")
    key = value
    if source and ("/" in value or value.endswith((".yaml", ".yml"))) and not Path(value).is_absolute():
        beside = Path(source).parent / value
        if beside.exists():
            key = str(beside)
    try:
        return _load(key)
    except Exception as exc:       # GeneratedCodeError, a broken manifest, ...: one line
        raise ValueError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None


def robot_of(info):
    """The scenario's robot from a validator's ValidationInfo (rr when validated without one)."""
    robot = (getattr(info, "context", None) or {}).get("robot")
    return robot if robot is not None else _load(DEFAULT)


def default_robot():
    return _load(DEFAULT)


def check_params(value: dict | None, robot) -> dict:
    """Parameter overrides by robot.parameter_names: an unknown key, or a value the robot refuses
    (a non-positive mass), is a one-line ValueError."""
    known = robot.parameter_names
    for key in value or {}:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}' of robot {robot.name} (known: {' '.join(known)})")
    robot.with_parameters(**(value or {}))
    return value


def belief(robot, overrides: dict | None):
    """A robot with parameter overrides of its defaults: a plant's truth, or a controller's belief
    (a separate object: the two never share a parameter vector)."""
    return _load_with(robot.folder, tuple(sorted((overrides or {}).items())))


@lru_cache(maxsize=256)
def _load_with(folder, items: tuple):
    from rrarm.model.robot import Robot
    return Robot.load(folder, **dict(items))


def vector(name: str, value, n: int, robot) -> tuple | None:
    """A per-joint list of n numbers (None stays None)."""
    if value is None:
        return None
    if len(value) != n:
        raise ValueError(f"must have {n} entries (one per joint of robot {robot.name}), got {len(value)}")
    return tuple(value)
