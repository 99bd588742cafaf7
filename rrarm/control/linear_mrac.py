"""State-feedback model-reference adaptive control of the linear plant (eq. 25), per joint j:
u_j = k_x^T x_j + k_r r_j, phi_j = (x_j, r_j), e_j = x_j - x_mj, k_j_dot = -gamma phi_j e_j^T P b with
A_m^T P + P A_m = -Q; x_j = (q_j, qd_j), x_mj = (q_dj, qd_dj) the reference model's state.  As a law
block (docs/design.md §3; `*` per joint):

```law LinearMRAC
A_m = [[0, 1], [-a_m0, -a_m1]]                  # W_m of eq. 24 in companion form
P = lyap(A_m, Q)                                # A_m^T P + P A_m = -Q
Pb = P @ [0, 1]                                 # P b, b = (0, 1)
e = q - q_d
edot = qd - qd_d
ePb = e * Pb[0] + edot * Pb[1]                  # e_j^T P b
tau = k_x1 * q + k_x2 * qd + k_r * r            # u_j = k_j^T phi_j
k_x1_dot = -gamma * q * ePb                     # k_j_dot = -gamma phi_j e_j^T P b
k_x2_dot = -gamma * qd * ePb
k_r_dot = -gamma * r * ePb
```

With the companion forms of eqs. 24-25 the matching gains are k_x* = (a_0 - a_m0, a_1 - a_m1) / b,
k_r* = b_m / b.  The linear block b^T P (sI - A_m)^-1 b is strictly positive real (checked in
rrarm.stability), which is what makes the loop hyperstable.  Meant to run inside ModelReference,
which supplies x_m as (q_d, qd_d) and r.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import casadi as ca
import numpy as np

from pydantic import Field, field_validator

from rrarm.model.spec_types import Gain, Number, Spec
from rrarm.control import certified
from rrarm.control.base import as_ca, gain_matrix, trajectory_desired
from rrarm.control.specs import sized


@dataclass(frozen=True)
class LinearMRAC:
    gamma: float = 10.0
    Q: tuple = ((1.0, 0.0), (0.0, 1.0))
    a_m1: float = 8.0
    a_m0: float = 25.0
    k0: tuple = (0.0, 0.0, 0.0)     # initial (k_x1, k_x2, k_r), same for every joint
    n: int = 2                      # joints: one copy of eq. 25 (and of this law) per joint
    name: ClassVar[str] = "linear_mrac"
    parametric: ClassVar[bool] = True
    # P solves a Lyapunov equation of the numbers (SciPy): the twin gets P b as its own input.
    derived_inputs: ClassVar[tuple] = ("Pb",)

    @property
    def n_states(self) -> int:
        return 3 * self.n

    @property
    def A_m(self) -> np.ndarray:
        return np.array([[0.0, 1.0], [-self.a_m0, -self.a_m1]])

    @property
    def P(self) -> np.ndarray:
        """P of A_m^T P + P A_m = -Q (checked SPD, A_m Hurwitz)."""
        from .lyapunov import lyapunov_P
        return lyapunov_P(self.A_m, np.asarray(self.Q, float))

    def initial_state(self):
        return np.tile(np.asarray(self.k0, float), self.n)

    def state_names(self):
        return [f"k_{n}_{j + 1}" for j in range(self.n) for n in ("x1", "x2", "r")]

    @cached_property
    def Pb(self) -> np.ndarray:
        """P b with b = (0, 1): the column of P the adaptation law uses."""
        return self.P[:, 1]

    def law(self, t, q, qd, xc, ref):
        Pb = as_ca(self.Pb)
        u, k_dot = [], []
        for j in range(self.n):
            k = xc[3 * j:3 * j + 3]
            phi = ca.vertcat(q[j], qd[j], ref["r"][j])
            e = ca.vertcat(q[j] - ref["q_d"][j], qd[j] - ref["qd_d"][j])
            u.append(ca.dot(k, phi))
            k_dot.append(-self.gamma * phi * ca.dot(e, Pb))
        return ca.vertcat(*u), ca.vertcat(*k_dot)

    desired = staticmethod(trajectory_desired)


def certified_law(c: LinearMRAC, t, q, qd, xc, sig, W_m=None):
    # VI.C, certificate linear_mrac, per joint j (one copy of eq. 25 each):
    #   x = (q_j, qd_j), x_m = (q_dj, qd_dj) the reference model's state, e = x - x_m, phi = (x, r_j)
    #   u_j = k_j^T phi, k_j = (k_x1, k_x2, k_r),   k_j_dot = -gamma phi e^T P b,   b = (0, 1)
    #   A_m = [[0, 1], [-a_m0, -a_m1]] (W_m of eq. 24, companion form),  A_m^T P + P A_m = -Q
    # W_m: (a_m1, a_m0) of the reference model the law runs in (default the law's own fields).
    a_m1, a_m0 = W_m if W_m is not None else (c.a_m1, c.a_m0)
    P = certified.lyapunov_P(np.array([[0.0, 1.0], [-a_m0, -a_m1]]), certified.m(c.Q))
    n = len(q)
    tau, k_dot = np.zeros(n), []
    for j in range(n):
        k = xc[3 * j:3 * j + 3]
        x, x_m = np.array([q[j], qd[j]]), np.array([sig["q_d"][j], sig["qd_d"][j]])
        phi = np.array([q[j], qd[j], sig["r"][j]])
        tau[j] = k @ phi
        k_dot.append(-float(c.gamma) * phi * ((x - x_m) @ P @ certified.B_COMPANION))
    return tau, np.concatenate(k_dot)


LinearMRAC.certified_law = staticmethod(certified_law)


class LinearLawSpec(Spec):
    gamma: Number = Field(10.0, gt=0)
    Q: Gain = 1.0
    # Q of A_m^T P + P A_m = -Q: 2x2, the companion state (y, ydot) of one joint.
    _q = field_validator("Q")(classmethod(lambda cls, v, info: sized(v, 2, info, None)))
    k0: tuple[Number, Number, Number] = (0.0, 0.0, 0.0)

    def build(self, ref, n: int = 2) -> LinearMRAC:
        """ref: the ReferenceModelSpec (a_m1, a_m0) the law's P is solved for."""
        Q = gain_matrix(self.Q, 2, "Q")
        return LinearMRAC(self.gamma, tuple(map(tuple, Q)), ref.a_m1, ref.a_m0, tuple(self.k0), n=n)
