"""Which robot a run moved, and what its joints measure: the analysis layer's single reading of
SimResult.meta (docs/design.md §4).

The simulator records meta['robot'] (a shipped name) and meta['robot_folder'] (its generated
folder) for arm plants.  Results without them -- written before robots were data, or built by hand
-- are of the RR arm when their plant is an arm (kind 'rr_arm', 'rr_arm_wall' or 'arm_wall') or unknown, since
that was the only robot then; linear and mass-spring plants have no robot.  A robot whose n differs
from the result's q.shape[1] is not the run's robot (None).
"""
from __future__ import annotations

import numpy as np

from rrarm.model.spec_robot import load_cached

UNITS = {"revolute": {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N m"},
         "prismatic": {"q": "m", "qd": "m/s", "qdd": "m/s^2", "tau": "N"}}
PAD = "pad"               # an axis a plant carries only to have two (the mass-spring's second)
# Task coordinates (the manifest's task.coordinates): the tip position, the planar last link's
# angle phi, and the pose's orientation error wx, wy, wz -- the vector part of the error
# quaternion, sin(angle / 2) times the axis, a pure number ("-").
TASK_UNITS = {"x": "m", "y": "m", "z": "m", "phi": "rad", "wx": "-", "wy": "-", "wz": "-"}


def robot_of(result):
    """The rrarm.Robot (at its default parameters) of the run, or None."""
    meta = getattr(result, "meta", None) or {}
    robot = meta.get("robot_folder") or meta.get("robot")
    if robot is None:
        plant = meta.get("plant")
        if plant is not None and "arm" not in str(plant):
            return None
        robot = "rr"
    if not isinstance(robot, str):          # a Robot object put there by hand
        found = robot
    else:
        try:
            found = load_cached(robot)
        except Exception:                   # noqa: BLE001 -- a folder that moved: no robot, not a crash
            return None
    return found if found.n == np.shape(result.q)[1] else None


def joint_types_of(result) -> tuple[str, ...]:
    """'revolute' / 'prismatic' per joint: meta['joint_types'] if recorded, else the robot's,
    else all revolute (the linear plant's outputs are angles of the paper's eq. 25)."""
    n = np.shape(result.q)[1]
    meta = getattr(result, "meta", None) or {}
    types = meta.get("joint_types")
    if types is None:
        robot = robot_of(result)
        types = robot.joint_types if robot is not None else ("revolute",) * n
    types = tuple(types)
    return types if len(types) == n else ("revolute",) * n


def unit(result, joint: int, quantity: str = "q") -> str:
    """The unit of q, qd, qdd or tau of a joint (0-based): rad, rad/s, rad/s^2, N m or m, m/s, m/s^2, N."""
    kind = joint_types_of(result)[joint]
    return UNITS["prismatic" if kind == PAD else kind][quantity]


def axes_of(result) -> list[int]:
    """The joints (0-based) the figures and metrics show: all but a plant's padding axes."""
    return [i for i, kind in enumerate(joint_types_of(result)) if kind != PAD]


def task_coordinates(result) -> list[tuple[str, str]]:
    """(name, unit) of each task coordinate of an operational-space or force run: the robot's
    (manifest task.coordinates), else the tip position x, y (the RR arm's, as the task metrics)."""
    robot = robot_of(result)
    task = robot.manifest.get("task") if robot is not None else None
    names = list(task["coordinates"]) if task and task.get("coordinates") else ["x", "y"]
    return [(name, TASK_UNITS.get(name, "-")) for name in names]


def det_J_unit(result) -> str:
    """The unit of det J of the task Jacobian: rows of the tip position in m per joint unit,
    angles and the pose's orientation rows pure numbers, so m^(position rows - prismatic joints)."""
    position = sum(1 for _, u in task_coordinates(result) if u == "m")
    power = position - sum(1 for kind in joint_types_of(result) if kind == "prismatic")
    return "-" if power == 0 else "m" if power == 1 else f"m^{power}" if power > 0 else f"1/m^{-power}"


def plant_parameters(result, robot) -> np.ndarray | None:
    """(N, n_p) result.p when it holds the robot's parameters (in robot.parameter_names order)."""
    p = np.asarray(getattr(result, "p", np.zeros((0, 0))))
    return p if p.ndim == 2 and p.shape[1] == len(robot.parameter_names) and len(p) else None
