"""PID with filtered derivative, paper eq. 27 (Simulink's parallel form) and Table II:

    u = Kp x + Ki/s x + Kd N s/(s + N) x
      = Kp x + Ki z_i + Kd N (x - z_f),   z_i' = x,   z_f' = N (x - z_f)

Four blocks: on the position errors q_i - q_di and on the velocity errors qd_i - qd_di of both
joints; joint i's torque is the sum of its two blocks.  The gains are negative because the error
is measured minus desired.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from rrarm.control.base import register, trajectory_desired


@dataclass(frozen=True)
class PIDBlock:
    Kp: float
    Ki: float
    Kd: float
    N: float

    def tf(self):
        """C(s) as a control.TransferFunction (without the filter factor when Kd = 0)."""
        import control
        s = control.tf("s")
        C = self.Kp + self.Ki / s
        if self.Kd:
            C = C + self.Kd * self.N * s / (s + self.N)
        return C

    def output(self, x, z_int, z_filt):
        """(u, z_int', z_filt')."""
        return (self.Kp * x + self.Ki * z_int + self.Kd * self.N * (x - z_filt), x, self.N * (x - z_filt))


# Table II of the paper.
TABLE_II = {
    "q1": PIDBlock(-37.81, -78.28, -4.541, 974.0),
    "q2": PIDBlock(-32.93, -67.78, -3.955, 921.0),
    "qd1": PIDBlock(-2.00, -315.0, 0.0, 100.0),
    "qd2": PIDBlock(-1.882, -98.42, 0.0, 100.0),
}
BLOCKS = ("q1", "q2", "qd1", "qd2")


@register
@dataclass(frozen=True)
class PID:
    blocks: dict            # name in BLOCKS -> PIDBlock
    name: ClassVar[str] = "pid"
    n_states: ClassVar[int] = 8   # (integrator, derivative filter) per block

    def initial_state(self):
        return np.zeros(8)

    def state_names(self):
        return [f"pid_{b}_{k}" for b in BLOCKS for k in ("int", "filt")]

    def law(self, t, q, qd, xc, ref):
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        inputs = {"q1": e[0], "q2": e[1], "qd1": edot[0], "qd2": edot[1]}
        tau = [0, 0]
        xc_dot = []
        for k, b in enumerate(BLOCKS):
            u, di, df = self.blocks[b].output(inputs[b], xc[2 * k], xc[2 * k + 1])
            tau[int(b[-1]) - 1] = tau[int(b[-1]) - 1] + u
            xc_dot += [di, df]
        return ca.vertcat(*tau), ca.vertcat(*xc_dot)

    desired = staticmethod(trajectory_desired)
