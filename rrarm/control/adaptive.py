"""Joint-space adaptive control, Slotine-Li form of paper eqs. 6-7 (corrected signs, docs/design.md §3):

    e = q - q_d,  s = edot + lambda e,  qrd = qd_d - lambda e,  qrdd = qdd_d - lambda edot
    tau = Y(q, qd, qrd, qrdd) theta_hat - K_D s                          (eq. 6)
    theta_hat_dot = -Gamma Y^T s                                          (eq. 7)

On any robot (`model`, the controller's belief: a rrarm.Robot, or ArmParameters for rr): theta_hat
has len(robot.theta_names) entries (rr: the 9 of eq. 22), or n more with the friction d1..dn.
Y takes the belief's p: eq. 22's Y does not depend on it (any valid p gives the same Y), a
standard-theta Y does through the known lengths L_i and g (docs/robots.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from rrarm.model.arm import as_robot
from rrarm.control.base import check_shape, register, robot_functions, trajectory_desired


@register
@dataclass(frozen=True)
class SlotineLi:
    K_D: np.ndarray          # (n, n)
    lam: np.ndarray          # (n, n) lambda, usually lambda I
    Gamma: np.ndarray        # (p, p) adaptation gain
    theta_hat0: np.ndarray   # (p,)
    friction: bool = False
    model: object = None     # Robot or ArmParameters (rr); None: rr with the paper's defaults
    name: ClassVar[str] = "adaptive"

    def __post_init__(self):
        robot, n = self.robot, self.robot.n
        p = self.n_theta
        if np.shape(self.theta_hat0) != (p,):
            raise ValueError(f"theta_hat0 must have {p} entries for robot {robot.name}, got {np.shape(self.theta_hat0)}")
        if np.shape(self.Gamma) != (p, p):
            raise ValueError(f"Gamma must be {p}x{p} for robot {robot.name}, got {np.shape(self.Gamma)}")
        for key in ("K_D", "lam"):
            check_shape(key, getattr(self, key), (n, n), robot)

    @property
    def robot(self):
        return as_robot(self.model)

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def n_theta(self) -> int:
        """len(theta), plus n with the friction parameters."""
        robot = self.robot
        return len(robot.theta_names) + (robot.n if self.friction else 0)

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
        fn, robot = robot_functions(self.robot), self.robot
        Y = (fn.Y_friction if self.friction else fn.Y)(q, qd, qrd, qrdd, ca.DM(robot.p))
        tau = ca.mtimes(Y, xc) - ca.mtimes(ca.DM(self.K_D), s)
        theta_hat_dot = -ca.mtimes(ca.DM(self.Gamma), ca.mtimes(Y.T, s))
        return tau, theta_hat_dot

    desired = staticmethod(trajectory_desired)
