"""The identities the Lyapunov certificates rest on, decided exactly on each robot's derivation
and recorded in its manifest ("lemmas"), so that rrarm-verify can apply the certificates of
derive/certificates/ (proved on an abstract model with these properties) to any robot:

- regressor_identity:          Y(q, qd, qrd, qrdd) theta(p) == H qrdd + C qrd + G      (paper eq. 21)
- regressor_identity_friction: Y_f theta_f(p) == H qrdd + C qrd + G + D qrd (+ F(qd), the declared
                               Coulomb friction and offsets, derive/joints.py)
- skew_symmetry:               Hdot - 2C is skew-symmetric, i.e. Hdot == C + C^T (Christoffel C)
- inertia_symmetric:           H == H^T

Each is a polynomial identity in the state, the trigonometric atoms and the parameters once the
theta expressions are substituted: sympy.expand decides it, with no trigonometric identity
needed (the derivation writes every angle term in one form).  A False is recorded, not raised:
the certificate is then refused for that robot, with the lemma named.
"""
from __future__ import annotations

import sympy as sp


def _zero(M) -> bool:
    return sp.Matrix(M).applyfunc(sp.expand) == sp.zeros(*sp.Matrix(M).shape)


def robot_lemmas(der) -> dict:
    c, dyn, reg, reg_f = der.chain, der.dynamics, der.regressor, der.regressor_friction
    tau_r = dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G
    theta = sp.Matrix(reg.theta_expr)
    theta_f = sp.Matrix(reg_f.theta_expr)
    Hdot = sum((sp.diff(dyn.H, c.q[i]) * c.qd[i] for i in range(c.n)), sp.zeros(c.n, c.n))
    return {
        "regressor_identity": _zero(reg.Y * theta - tau_r),
        "regressor_identity_friction": _zero(reg_f.Y * theta_f - tau_r - dyn.D * reg.qrd - dyn.F),
        "skew_symmetry": _zero(Hdot - dyn.C - dyn.C.T),
        "inertia_symmetric": _zero(dyn.H - dyn.H.T),
    }
