"""What the controllers' scenario specs share: gains sized by the scenario's robot (a scalar, a
length-n list or an n x n matrix), parameter overrides of the controller's belief (`model:`), the
length of theta and theta_hat0."""
from __future__ import annotations

import numpy as np
from pydantic import ValidationInfo

from rrarm.control.base import gain_matrix
from rrarm.model.spec_robot import check_params, robot_of


def sized(value, n: int, info, robot) -> object:
    """Field validator body: the gain must give an n x n matrix for the robot (robot None: no name)."""
    try:
        gain_matrix(value, n, info.field_name, robot.name if robot is not None else None)
    except ValueError as exc:
        raise ValueError(str(exc).removeprefix(f"{info.field_name} ")) from None
    return value


def joint_gain(cls, v, info: ValidationInfo):
    """n x n for the robot's n joints (K_P, K_D, lambda)."""
    robot = robot_of(info)
    return sized(v, robot.n, info, robot)


def model_params(cls, v, info: ValidationInfo):
    return check_params(v, robot_of(info))


def n_theta(robot, friction: bool) -> int:
    """len(theta) of the robot's manifest, or len(theta_friction) with friction: theta, d1..dn and
    the declared Coulomb and offset terms (rr: 9 of eq. 22, or 11)."""
    return len(robot.theta_friction_names if friction else robot.theta_names)


def theta0(value, n: int) -> np.ndarray:
    theta = np.zeros(n) if value == "zeros" else np.asarray(value, float)
    if theta.shape != (n,):
        raise ValueError(f"theta_hat0 must have {n} entries, got {theta.size}")
    return theta
