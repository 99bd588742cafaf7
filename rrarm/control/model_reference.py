"""Model-reference structure of paper VI.C (Fig. 3): a reference model W_m per joint, driven by
the command r, produces the desired q_d, qd_d, qdd_d that an inner controller tracks (the notation of
law blocks: docs/design.md §3):

```law ModelReference
qdd_d = -a_m1 * yd_m - a_m0 * y_m + b_m * r     # W_m = b_m / (s^2 + a_m1 s + a_m0) per joint (eq. 24)
y_m_dot = yd_m
yd_m_dot = qdd_d
tau, inner_dot = inner(y_m, yd_m, qdd_d)        # the inner law tracks q_d = y_m, qd_d = yd_m, qdd_d
```

eq. 24: a_m1 = 8, a_m0 = 25, b_m = 1.  xc = (y_m1..y_mn, yd_m1..yd_mn, inner states...), one W_m
per joint (n = the inner law's joints).  The inner controller still sees r in ref.

The hybrid of paper VII.B (Fig. 8) is a Sum inside it, the MRAC law and the PID in parallel:

```law Sum
tau_1, part1_dot = part(1)                      # the MRAC law (Slotine-Li, or the linear law)
tau_2, part2_dot = part(2)                      # the PID
tau = tau_1 + tau_2
```
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from pydantic import Field

from rrarm.model.spec_types import Number, Spec
from rrarm.control import certified
from rrarm.control.base import Controller


@dataclass(frozen=True)
class ReferenceModel:
    a_m1: float = 8.0
    a_m0: float = 25.0
    b_m: float = 1.0
    parametric: ClassVar[bool] = True

    def derivatives(self, x_m, r):
        """(yd_m, ydd_m) for x_m = (y_m1..y_mn, yd_m1..yd_mn)."""
        n = x_m.shape[0] // 2
        y, yd = x_m[0:n], x_m[n:2 * n]
        return yd, -self.a_m1 * yd - self.a_m0 * y + self.b_m * r


@dataclass(frozen=True)
class ModelReference:
    inner: Controller
    model: ReferenceModel = ReferenceModel()
    name: ClassVar[str] = "model_reference"
    parametric: ClassVar[bool] = True

    @property
    def n(self) -> int:
        return getattr(self.inner, "n", 2)

    @property
    def n_states(self) -> int:
        return 2 * self.n + self.inner.n_states

    def initial_state(self):
        return np.concatenate([np.zeros(2 * self.n), self.inner.initial_state()])

    def state_names(self):
        n = self.n
        return [*(f"y_m{i + 1}" for i in range(n)), *(f"yd_m{i + 1}" for i in range(n)), *self.inner.state_names()]

    def desired(self, t, xc, ref) -> dict:
        n = self.n
        yd, ydd = self.model.derivatives(xc[0:2 * n], ref["r"])
        return {"q_d": xc[0:n], "qd_d": yd, "qdd_d": ydd}

    def law(self, t, q, qd, xc, ref):
        inner_ref = {**ref, **self.desired(t, xc, ref)}
        tau, inner_dot = self.inner.law(t, q, qd, xc[2 * self.n:], inner_ref)
        return tau, ca.vertcat(inner_ref["qd_d"], inner_ref["qdd_d"], inner_dot)


@dataclass(frozen=True)
class Sum:
    """Parallel combination (hybrid PID + MRAC, paper VII.B, Fig. 8): tau = sum of the parts'
    torques; the states are stacked in order."""

    parts: tuple
    name: ClassVar[str] = "sum"
    parametric: ClassVar[bool] = True

    @property
    def n(self) -> int:
        return getattr(self.parts[0], "n", 2)

    @property
    def n_states(self) -> int:
        return sum(c.n_states for c in self.parts)

    def initial_state(self):
        return np.concatenate([c.initial_state() for c in self.parts])

    def state_names(self):
        return [n for c in self.parts for n in c.state_names()]

    def desired(self, t, xc, ref) -> dict:
        return self.parts[0].desired(t, xc[: self.parts[0].n_states], ref)

    def law(self, t, q, qd, xc, ref):
        tau, dots, k = 0, [], 0
        for c in self.parts:
            tau_c, dot_c = c.law(t, q, qd, xc[k:k + c.n_states], ref)
            tau, k = tau + tau_c, k + c.n_states
            dots.append(dot_c)
        return tau, ca.vertcat(*dots)


# -- the certified laws (rrarm.control.certified) ------------------------------------------------------
def certified_model_reference(c: ModelReference, t, q, qd, xc, sig):
    # Fig. 3 / eq. 24: one W_m = b_m / (s^2 + a_m1 s + a_m0) per joint, driven by the command r:
    #   xc = (y_m (n), yd_m (n), inner states),  ydd_m = -a_m1 yd_m - a_m0 y_m + b_m r
    #   the inner law tracks q_d = y_m, qd_d = yd_m, qdd_d = ydd_m (and still sees r);
    #   xc_dot = (yd_m, ydd_m, inner's)
    n, W = len(q), c.model
    y, yd = xc[:n], xc[n:2 * n]
    ydd = certified.reference_model_ydd(float(W.a_m1), float(W.a_m0), float(W.b_m), y, yd, sig["r"])
    inner_sig = {**sig, "q_d": y, "qd_d": yd, "qdd_d": ydd}
    tau, inner_dot = certified.call(certified.law_of(c.inner), c.inner, t, q, qd, xc[2 * n:], inner_sig,
                                    W_m=(float(W.a_m1), float(W.a_m0)))
    return tau, np.concatenate([yd, ydd, np.asarray(inner_dot, float).ravel()])


def certified_sum(c: Sum, t, q, qd, xc, sig, W_m=None):
    # hybrid (VII.B, Fig. 8), certificates hybrid_adaptive_pid / hybrid_linear_mrac_pid:
    #   tau = tau_law + u_pid, the parts' states stacked in order; the same references for all
    tau, dots, k = np.zeros(len(q)), [], 0
    for part in c.parts:
        tau_p, dot_p = certified.call(certified.law_of(part), part, t, q, qd, xc[k:k + part.n_states], sig, W_m=W_m)
        tau, k = tau + tau_p, k + part.n_states
        dots.append(np.asarray(dot_p, float).ravel())
    if k != len(xc):
        raise ValueError(f"the parts' states add up to {k}, the sum has {len(xc)}")
    return tau, np.concatenate(dots)


ModelReference.certified_law = staticmethod(certified_model_reference)
Sum.certified_law = staticmethod(certified_sum)


# -- the scenario side: mrac, pid and hybrid share the reference model ---------------------------
class ReferenceModelSpec(Spec):
    a_m1: Number = Field(8.0, gt=0, description="W_m = b_m / (s^2 + a_m1 s + a_m0), eq. 24, one per joint")
    a_m0: Number = Field(25.0, gt=0)
    b_m: Number = 1.0

    def build(self):
        return ReferenceModel(self.a_m1, self.a_m0, self.b_m)


class ModelReferenceSpec(Spec):
    """Shared by mrac, pid and hybrid: a reference model W_m per joint driven by the pulse command r."""

    reference_model: ReferenceModelSpec = Field(default_factory=ReferenceModelSpec)

    def wrap(self, inner):
        return ModelReference(inner, self.reference_model.build())
