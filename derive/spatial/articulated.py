"""H by the composite-rigid-body algorithm and forward dynamics by the articulated-body algorithm
(Featherstone, "Rigid Body Dynamics Algorithms", 2008: table 6.2 and table 7.1), as CasADi SX
graphs on the kinematics of derive/spatial/kinematics.py: spatial vectors [w; v] in the link frames
L_i, theta's standard parameters per link, a_0 = [0; -g] (gravity as a base acceleration).

Transforms between L_{i-1} and L_i, (R, p) = T(L_{i-1} -> L_i):

    motion to the child   X [w; v]   = [R^T w;  R^T (v + w x p)]
    force to the parent   X^T [n; f] = [R n + p x R f;  R f]
    inertia to the parent X^T I X    (I = [[A, B], [B^T, C]], 3x3 blocks, A and C symmetric)

A rigid body's I = [[I_O, [h]x], [[h]x^T, m E]] (h = m c): carried to the parent as the 10 numbers
theta (rigid_to_parent); an articulated-body inertia is a general symmetric 6x6 (to_parent).
Symmetric blocks are built from their upper triangles, so only those entries are computed.

The products by R are written with the carried quantity first (M R^T, then (M R^T)^T R^T; n^T R^T):
CasADi lays out the generated C depth-first along the first operands, so a joint's cos q and
sin q are then computed with no other joint angle read between them, and gcc -O2/-O3 pairs them
into one sincos call: in H, 6 of the panda's 6 pairs and 4 of the PUMA's 5 (1 and 1 with R
first).  The operation counts fall too (panda H 772 -> 757, C 2683 -> 2479).
"""
from __future__ import annotations

import casadi as ca

from .kinematics import Kinematics, cross, dm, motion_to_child


def _symmetric(M) -> ca.SX:
    """The symmetric 3x3 whose upper triangle is M's (the lower entries of M are never used)."""
    return ca.vertcat(ca.horzcat(M[0, 0], M[0, 1], M[0, 2]), ca.horzcat(M[0, 1], M[1, 1], M[1, 2]),
                      ca.horzcat(M[0, 2], M[1, 2], M[2, 2]))


def _skew(a) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]), ca.horzcat(-a[1], a[0], 0))


def _rotated(R, M) -> ca.SX:
    """R M R^T = (M R^T)^T R^T for a symmetric M (M's entries first: the module's docstring)."""
    return _symmetric(ca.mtimes(ca.mtimes(M, R.T).T, R.T))


def _rotate(R, x) -> ca.SX:
    """R x = (x^T R^T)^T (x's entries first)."""
    return ca.mtimes(x.T, R.T).T


def force_to_parent(n, f, R, p):
    """X^T [n; f] = [R n + p x R f; R f] (derive/spatial/kinematics.py's, the products x first)."""
    Rf = _rotate(R, f)
    return _rotate(R, n) + cross(p, Rf), Rf


def inertia_times(th, w, v):
    """I [w; v] = [I_O w + h x v; m v - h x w] for one link's theta (10,)."""
    return ca.mtimes(_theta_inertia(th), w) + cross(th[1:4], v), th[0] * v - cross(th[1:4], w)


def _theta_inertia(th) -> ca.SX:
    return ca.vertcat(ca.horzcat(th[4], th[5], th[6]), ca.horzcat(th[5], th[7], th[8]),
                      ca.horzcat(th[6], th[8], th[9]))


def rigid_to_parent(th, R, p) -> ca.SX:
    """A link's theta (m, h, I_O about L_i's origin, axes of L_i) in L_{i-1}: m, h' = R h + m p and
    I_O' = R I_O R^T - [h_r]x [p]x - [p]x [h_r]x - m [p]x^2 (h_r = R h; the parallel-axis theorem),
    written with k = h_r + m p / 2 as I_O' = R I_O R^T - (p k^T + k p^T) + 2 (p . k) E."""
    m = th[0]
    h = _rotate(R, th[1:4])
    k = h + 0.5 * m * p
    I = _rotated(R, _theta_inertia(th)) - ca.mtimes(p, k.T) - ca.mtimes(k, p.T) + 2 * ca.dot(p, k) * ca.SX.eye(3)
    return ca.vertcat(m, h + m * p, I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])


def crba(kin: Kinematics, theta, n: int) -> ca.SX:
    """H without the armature (Featherstone table 6.2): the composite inertias I^c_i = I_i + sum of
    the children's X^T I^c X, then F = I^c_i S_i carried towards the base, H_ji = S_j^T F (j <= i),
    the lower triangle mirrored from the upper (H == H^T exactly)."""
    Ic = [theta[10 * i:10 * i + 10] for i in range(n)]
    for i in reversed(range(1, n)):
        Ic[i - 1] = Ic[i - 1] + rigid_to_parent(Ic[i], kin.R[i], kin.p[i])
    H = ca.SX.zeros(n, n)
    for i in range(n):
        sw, sv = (dm(s) for s in kin.S[i])
        fn, ff = inertia_times(Ic[i], sw, sv)
        for j in reversed(range(i + 1)):
            if j < i:
                fn, ff = force_to_parent(fn, ff, kin.R[j + 1], kin.p[j + 1])
            H[j, i] = ca.dot(dm(kin.S[j][0]), fn) + ca.dot(dm(kin.S[j][1]), ff)
            H[i, j] = H[j, i]
    return H


class ArticulatedInertia:
    """I = [[A, B], [B^T, C]] on [w; v] (A, C symmetric 3x3 SX)."""

    def __init__(self, A, B, C):
        self.A, self.B, self.C = A, B, C

    @classmethod
    def rigid(cls, th) -> "ArticulatedInertia":
        return cls(_theta_inertia(th), _skew(th[1:4]), th[0] * ca.SX.eye(3))

    def times(self, w, v):
        return ca.mtimes(self.A, w) + ca.mtimes(self.B, v), ca.mtimes(self.B.T, w) + ca.mtimes(self.C, v)

    def __add__(self, other):
        return ArticulatedInertia(self.A + other.A, self.B + other.B, self.C + other.C)

    def minus_outer(self, Uw, Uv, scale) -> "ArticulatedInertia":
        """I - U U^T scale, U = [Uw; Uv]."""
        Sw, Sv = scale * Uw, scale * Uv
        return ArticulatedInertia(_symmetric(self.A - ca.mtimes(Sw, Uw.T)), self.B - ca.mtimes(Sw, Uv.T),
                                  _symmetric(self.C - ca.mtimes(Sv, Uv.T)))

    def to_parent(self, R, p) -> "ArticulatedInertia":
        """X^T I X: rotated, A_r = R A R^T, B_r = R B R^T, C_r = R C R^T, then moved by p (the force
        transform [[E, [p]x], [0, E]]): C' = C_r, B' = B_r + [p]x C_r,
        A' = A_r + B_r [p]x^T + [p]x B'^T (symmetric: only the upper triangle is formed)."""
        A, B, C = _rotated(R, self.A), ca.mtimes([R, self.B, R.T]), _rotated(R, self.C)
        P = _skew(p)
        B1 = B + ca.mtimes(P, C)
        return ArticulatedInertia(_symmetric(A - ca.mtimes(B, P) + ca.mtimes(P, B1.T)), B1, C)


def motion_product(w, v, mw, mv):
    """[w; v] x [mw; mv] = [w x mw; w x mv + v x mw]."""
    return cross(w, mw), cross(w, mv) + cross(v, mw)


def aba(kin: Kinematics, theta, qd, tau, Ia, gravity) -> ca.SX:
    """qdd with H qdd + C qd + G = tau (H including diag(Ia)), Featherstone table 7.1 in link frames:

    pass 1 (base to tip): v_i = X_i v_{i-1} + S_i qd_i,  c_i = v_i x S_i qd_i,
                          I^A_i = I_i,  p^A_i = v_i x* I_i v_i;
    pass 2 (tip to base): U_i = I^A_i S_i,  D_i = S_i^T U_i + Ia_i,  u_i = tau_i - S_i^T p^A_i,
                          I^a = I^A_i - U_i U_i^T / D_i,  p^a = p^A_i + I^a c_i + U_i u_i / D_i,
                          I^A_{i-1} += X_i^T I^a X_i,  p^A_{i-1} += X_i^T p^a;
    pass 3 (base to tip): a' = X_i a_{i-1} + c_i,  qdd_i = (u_i - U_i^T a') / D_i,
                          a_i = a' + S_i qdd_i,  a_0 = [0; -g].
    The armature enters D_i only: the rotor's inertia Ia_i about joint i reflects onto qdd_i alone."""
    n = len(kin.R)
    S = [(dm(sw), dm(sv)) for sw, sv in kin.S]
    zero = ca.SX.zeros(3)
    w, v = zero, zero
    c, IA, pA = [], [], []
    for i in range(n):
        w, v = motion_to_child(w, v, kin.R[i], kin.p[i])
        sw, sv = S[i][0] * qd[i], S[i][1] * qd[i]
        w, v = w + sw, v + sv
        c.append(motion_product(w, v, sw, sv))
        th = theta[10 * i:10 * i + 10]
        Iv_n, Iv_f = inertia_times(th, w, v)
        IA.append(ArticulatedInertia.rigid(th))
        pA.append([cross(w, Iv_n) + cross(v, Iv_f), cross(w, Iv_f)])
    U, Dinv, u = [None] * n, [None] * n, [None] * n
    for i in reversed(range(n)):
        sw, sv = S[i]
        Uw, Uv = IA[i].times(sw, sv)
        U[i] = (Uw, Uv)
        Dinv[i] = 1 / (ca.dot(sw, Uw) + ca.dot(sv, Uv) + Ia[i])
        u[i] = tau[i] - ca.dot(sw, pA[i][0]) - ca.dot(sv, pA[i][1])
        if i == 0:
            break
        Ia_i = IA[i].minus_outer(Uw, Uv, Dinv[i])
        an, af = Ia_i.times(*c[i])
        k = u[i] * Dinv[i]
        pn, pf = force_to_parent(pA[i][0] + an + Uw * k, pA[i][1] + af + Uv * k, kin.R[i], kin.p[i])
        IA[i - 1] = IA[i - 1] + Ia_i.to_parent(kin.R[i], kin.p[i])
        pA[i - 1] = [pA[i - 1][0] + pn, pA[i - 1][1] + pf]
    aw, av = zero, dm(-gravity)
    qdd = []
    for i in range(n):
        aw, av = motion_to_child(aw, av, kin.R[i], kin.p[i])
        aw, av = aw + c[i][0], av + c[i][1]
        qdd.append((u[i] - ca.dot(U[i][0], aw) - ca.dot(U[i][1], av)) * Dinv[i])
        aw, av = aw + S[i][0] * qdd[i], av + S[i][1] * qdd[i]
    return ca.vertcat(*qdd)
