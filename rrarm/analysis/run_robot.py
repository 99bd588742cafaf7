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

UNITS = {"revolute": {"q": "rad", "qd": "rad/s", "tau": "N m"},
         "prismatic": {"q": "m", "qd": "m/s", "tau": "N"}}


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
    """The unit of q, qd or tau of a joint (0-based): rad, rad/s, N m or m, m/s, N."""
    return UNITS[joint_types_of(result)[joint]][quantity]


def plant_parameters(result, robot) -> np.ndarray | None:
    """(N, n_p) result.p when it holds the robot's parameters (in robot.parameter_names order)."""
    p = np.asarray(getattr(result, "p", np.zeros((0, 0))))
    return p if p.ndim == 2 and p.shape[1] == len(robot.parameter_names) and len(p) else None
