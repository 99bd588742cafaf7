"""PD regulation, paper eq. 1 (sign of docs/design.md §3):

    tau = -K_P e - K_D qd  (+ G_hat(q) with gravity compensation),   e = q - q_d
    V = 1/2 qd^T H qd + 1/2 e^T K_P e,   Vdot = -qd^T (K_D + D) qd   (eqs. 2-4)

On any robot: `model` is the controller's belief (a rrarm.Robot, or ArmParameters for rr), whose
G(q) the compensation uses; K_P, K_D are n x n for its n joints.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

from rrarm.model.arm import ArmParameters, as_robot
from rrarm.control.base import Stateless, check_shape, no_states, register, robot_functions, trajectory_desired


@register
@dataclass(frozen=True)
class PD(Stateless):
    K_P: np.ndarray
    K_D: np.ndarray
    gravity_compensation: bool = False
    model: object = field(default_factory=ArmParameters)   # the controller's belief: Robot or ArmParameters (rr)
    name: ClassVar[str] = "pd"

    def __post_init__(self):
        n = self.robot.n
        for key in ("K_P", "K_D"):
            check_shape(key, getattr(self, key), (n, n), self.robot)

    @property
    def robot(self):
        return as_robot(self.model)

    @property
    def n(self) -> int:
        return self.robot.n

    def law(self, t, q, qd, xc, ref):
        e = q - ref["q_d"]
        tau = -ca.mtimes(ca.DM(self.K_P), e) - ca.mtimes(ca.DM(self.K_D), qd)
        if self.gravity_compensation:
            tau = tau + robot_functions(self.robot).G(q, self.robot.p)
        return tau, no_states()

    desired = staticmethod(trajectory_desired)
