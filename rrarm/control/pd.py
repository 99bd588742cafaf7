"""PD regulation, paper eq. 1 (sign of docs/design.md §3):

    tau = -K_P e - K_D qd  (+ G_hat(q) with gravity compensation),   e = q - q_d
    V = 1/2 qd^T H qd + 1/2 e^T K_P e,   Vdot = -qd^T (K_D + D) qd   (eqs. 2-4)
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

from rrarm.model.arm import ArmParameters
from rrarm.model.symbolic import functions
from rrarm.control.base import Stateless, no_states, register, trajectory_desired


@register
@dataclass(frozen=True)
class PD(Stateless):
    K_P: np.ndarray
    K_D: np.ndarray
    gravity_compensation: bool = False
    model: ArmParameters = field(default_factory=ArmParameters)   # the controller's belief
    name: ClassVar[str] = "pd"

    def law(self, t, q, qd, xc, ref):
        e = q - ref["q_d"]
        tau = -ca.mtimes(ca.DM(self.K_P), e) - ca.mtimes(ca.DM(self.K_D), qd)
        if self.gravity_compensation:
            tau = tau + functions().G(q, self.model.vector())
        return tau, no_states()

    desired = staticmethod(trajectory_desired)
