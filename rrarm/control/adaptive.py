"""Joint-space adaptive control, Slotine-Li form of paper eqs. 6-7 (corrected signs, docs/design.md §3):

    e = q - q_d,  s = edot + lambda e,  qrd = qd_d - lambda e,  qrdd = qdd_d - lambda edot
    tau = Y(q, qd, qrd, qrdd) theta_hat - K_D s                          (eq. 6)
    theta_hat_dot = -Gamma Y^T s                                          (eq. 7)

theta_hat has the 9 entries of eq. 22, or 11 with the friction pair d1, d2.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from rrarm.model.arm import ArmParameters
from rrarm.model.symbolic import functions
from rrarm.control.base import register, trajectory_desired

# Eq. 22's Y (and Y_friction) do not depend on the physical parameters; their input p is given
# the nominal arm's (any valid p gives the same Y).
_NOMINAL_P = ca.DM(ArmParameters().vector())


@register
@dataclass(frozen=True)
class SlotineLi:
    K_D: np.ndarray          # (2, 2)
    lam: np.ndarray          # (2, 2) lambda, usually lambda I
    Gamma: np.ndarray        # (p, p) adaptation gain
    theta_hat0: np.ndarray   # (p,)
    friction: bool = False
    name: ClassVar[str] = "adaptive"

    def __post_init__(self):
        p = 11 if self.friction else 9
        if np.shape(self.theta_hat0) != (p,):
            raise ValueError(f"theta_hat0 must have {p} entries, got {np.shape(self.theta_hat0)}")
        if np.shape(self.Gamma) != (p, p):
            raise ValueError(f"Gamma must be {p}x{p}, got {np.shape(self.Gamma)}")

    @property
    def n_states(self) -> int:
        return len(self.theta_hat0)

    def initial_state(self):
        return np.asarray(self.theta_hat0, float)

    def state_names(self):
        return [f"theta_hat{i + 1}" for i in range(self.n_states)]

    def sliding(self, q, qd, ref):
        """(s, qrd, qrdd) of the corrected eq. 8."""
        lam = ca.DM(self.lam)
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        qrd = ref["qd_d"] - ca.mtimes(lam, e)
        qrdd = ref["qdd_d"] - ca.mtimes(lam, edot)
        return qd - qrd, qrd, qrdd

    def law(self, t, q, qd, xc, ref):
        s, qrd, qrdd = self.sliding(q, qd, ref)
        Y = (functions().Y_friction if self.friction else functions().Y)(q, qd, qrd, qrdd, _NOMINAL_P)
        tau = ca.mtimes(Y, xc) - ca.mtimes(ca.DM(self.K_D), s)
        theta_hat_dot = -ca.mtimes(ca.DM(self.Gamma), ca.mtimes(Y.T, s))
        return tau, theta_hat_dot

    desired = staticmethod(trajectory_desired)
