"""Computed torque, paper VI.B:

    tau = H_hat(q) (qdd_d - K_D edot - K_P e) + C_hat(q, qd) qd + D_hat qd + G_hat(q)

With an exact model the error obeys edd + K_D edot + K_P e = 0.  `model` is the controller's
belief of the arm's parameters (a rrarm.Robot of any n, or ArmParameters for rr): give it wrong
values to see what model error does.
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
class ComputedTorque(Stateless):
    K_P: np.ndarray
    K_D: np.ndarray
    model: object = field(default_factory=ArmParameters)   # Robot or ArmParameters (rr)
    name: ClassVar[str] = "computed_torque"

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
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        v = ref["qdd_d"] - ca.mtimes(ca.DM(self.K_D), edot) - ca.mtimes(ca.DM(self.K_P), e)
        # inverse_dynamics = H v + (C + D) qd + G, with the believed parameters.
        return robot_functions(self.robot).inverse_dynamics(q, qd, v, self.robot.p), no_states()

    desired = staticmethod(trajectory_desired)
