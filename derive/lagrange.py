"""Lagrangian dynamics of a planar chain of revolute and prismatic joints (paper eq. 5):

    H(q) qdd + C(q, qd) qd + D qd + G(q) + F(qd) = tau

    T = 1/2 qd^T H(q) qd,   V = sum_i m_i g y_ci(q),   L = T - V
    C_kj = sum_i c_ijk qd_i,  c_ijk = 1/2 (dH_kj/dq_i + dH_ki/dq_j - dH_ij/dq_k)
           (Christoffel symbols of the first kind, so Hdot - 2C is skew-symmetric)
    G = dV/dq,   D = diag(d)

with the joint terms a description declares (derive/joints.py): the reflected armature
Im_i gear_i^2 on H's diagonal (a rotor turning gear_i times as fast as its joint adds
1/2 Im_i (gear_i qd_i)^2 to T, and nothing to C: it is constant), and
F_i = Fc_i tanh(qd_i / eps) + offset_i (zero without them).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .chain import PlanarChain


@dataclass(frozen=True)
class Dynamics:
    chain: PlanarChain
    H: sp.Matrix      # (n, n) joint-space inertia
    C: sp.Matrix      # (n, n) Coriolis/centripetal matrix (Christoffel form)
    G: sp.Matrix      # (n, 1) gravity torque
    D: sp.Matrix      # (n, n) viscous friction
    F: sp.Matrix      # (n, 1) Coulomb friction and offsets, Fc_i tanh(qd_i / eps) + offset_i
    fk: sp.Matrix     # (2, 1) tip position (x, y)
    J: sp.Matrix      # (2, n) tip Jacobian d fk / dq
    Jdot: sp.Matrix   # (2, n) time derivative of J along qd
    T: sp.Expr        # kinetic energy
    V: sp.Expr        # potential energy


def absolute_angles(chain: PlanarChain) -> list:
    """phi_i, the angle of link i from +x (q_1 + ... + q_i for an all-revolute chain)."""
    return [chain.phi(i) for i in range(chain.n)]


def _kernel(kind_a, phi_a, kind_b, phi_b):
    """Dot product of two unit vectors of the plane: e(phi) = (cos, sin) ('e') or its normal
    e_perp(phi) = (-sin, cos) ('p'):  e.e = p.p = cos(a - b),  e_a.p_b = sin(a - b),  p_a.e_b = sin(b - a)."""
    if kind_a == kind_b:
        return sp.cos(phi_a - phi_b)
    return sp.sin(phi_a - phi_b) if kind_a == "e" else sp.sin(phi_b - phi_a)


def _velocity_columns(chain: PlanarChain, i: int) -> list[list]:
    """Columns j of d(centre of mass i)/d(qd_j) as lists of (coefficient, kind, segment): the
    point is sum_a rho_a e(phi_a); a revolute q_j turns every segment a >= j (rho_a e_perp(phi_a)),
    a prismatic q_j stretches segment j (e(phi_j))."""
    cols = []
    for j in range(chain.n):
        if j > i:
            cols.append([])
        elif chain.revolute(j):
            cols.append([(chain.rho(a, i), "p", a) for a in range(j, i + 1)])
        else:
            cols.append([(sp.S.One, "e", j)])
    return cols


def derive_dynamics(chain: PlanarChain) -> Dynamics:
    n, q, qd = chain.n, chain.q, chain.qd
    phi = absolute_angles(chain)

    # H = sum_i m_i Jv_i^T Jv_i + I_i Jw_i^T Jw_i, written in closed form rather than expanded
    # and re-simplified: the columns of Jv_i are combinations of the unit vectors e(phi_a),
    # e_perp(phi_a) (_velocity_columns), whose dot products are cos/sin of angle differences
    # (_kernel); Jw_i has a 1 for each revolute joint j <= i.  For an all-revolute chain this is
    #   H_jk = sum_{i >= max(j,k)} [ m_i sum_{a=j..i} sum_{b=k..i} r_a r_b cos(phi_a - phi_b) + I_i ].
    H = sp.zeros(n, n)
    columns = [_velocity_columns(chain, i) for i in range(n)]
    for j in range(n):
        for k in range(j, n):
            h = sp.S.Zero
            for i in range(max(j, k), n):
                cj, ck = columns[i][j], columns[i][k]
                h += chain.m[i] * sum((ca * cb * _kernel(ka, phi[a], kb, phi[b]) for ca, ka, a in cj for cb, kb, b in ck),
                                      sp.S.Zero)
                if chain.revolute(j) and chain.revolute(k):
                    h += chain.I[i]
            if j == k and chain.Im:
                h += chain.Im[j] * chain.gear[j] ** 2
            H[j, k] = H[k, j] = sp.expand(h)

    T = sp.Rational(1, 2) * (qd.T * H * qd)[0, 0]
    # Height of centre of mass i: sum_a rho_a sin(phi_a).
    com_y = [sum((chain.rho(a, i) * sp.sin(phi[a]) for a in range(i + 1)), sp.S.Zero) for i in range(n)]
    V = sum((chain.m[i] * chain.g * com_y[i] for i in range(n)), sp.S.Zero)

    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                (sp.Rational(1, 2) * (sp.diff(H[k, j], q[i]) + sp.diff(H[k, i], q[j]) - sp.diff(H[i, j], q[k])) * qd[i]
                 for i in range(n)),
                sp.S.Zero,
            )
    C = C.applyfunc(sp.expand)
    G = sp.Matrix([sp.expand(sp.diff(V, qi)) for qi in q])
    D = sp.diag(*chain.d)
    F = sp.Matrix([(chain.Fc[i] * sp.tanh(qd[i] / chain.eps[0]) if chain.Fc else 0)
                   + (chain.offset[i] if chain.offset else 0) for i in range(n)])

    # Tip: the last link's segments at full length.
    tip_rho = [chain.L[a] if chain.revolute(a) else q[a] + chain.L[a] for a in range(n)]
    fk = sp.Matrix([sum((r * sp.cos(phi[a]) for a, r in enumerate(tip_rho)), sp.S.Zero),
                    sum((r * sp.sin(phi[a]) for a, r in enumerate(tip_rho)), sp.S.Zero)])
    J = fk.jacobian(q)
    Jdot = sum((sp.diff(J, q[i]) * qd[i] for i in range(n)), sp.zeros(2, n))
    return Dynamics(chain, H, C, G, D, F, fk, J, Jdot, T, V)
