"""Kinematics and dynamics of a spatial chain (derive/spatial/model.py) as CasADi SX graphs.

SX is a DAG: every intermediate of the recursions is a node shared by all that use it, which is
what keeps a 6-DOF arm's code small and its derivation quick (SymPyBotics does the same with a new
symbol per intermediate).  theta holds, per link, the standard inertial parameters
[m, m c (3), I_O (6: xx xy xz yy yz zz)], I_O = I_C + m (c^T c E - c c^T) the inertia about the
link frame's origin; the dynamics are linear in theta.

Recursive Newton-Euler (Featherstone's spatial vectors [w; v] in link frames; v_0 = 0,
a_0 = [0; -g] so that gravity enters as a base acceleration):

    w_i = R^T w_{i-1} + s_w qd_i,   v_i = R^T (v_{i-1} + w_{i-1} x p) + s_v qd_i
    a_i = X_i a_{i-1} + S_i qdd_i + v_i x_m S_i qd_i
    f_i = I_i a_i + v_i x_f I_i v_i,        I_i [w; v] = [I_O w + h x v;  m v - h x w]
    tau_i = S_i^T f_i,   f_{i-1} += X_i^T f_i    (n += R n_i + p x R f_i,  f += R f_i)

(R, p) = T(L_{i-1} -> L_i) = A M(q_i) B; S_i = (s_w, s_v) the joint's motion in L_i (constant):
revolute s_w = R_B^T u, s_v = R_B^T (u x p_B); prismatic s_w = 0, s_v = R_B^T u.

H: its columns are RNEA(q, 0, e_j) without gravity (rows i >= j, mirrored: H == H^T exactly);
G = RNEA(q, 0, 0); C from the Christoffel symbols of H,
    C = 1/2 (Hdot + d(H qd)/dq - (d(H qd)/dq)^T),   Hdot = sum_k dH/dq_k qd_k
so Hdot - 2C = (d(H qd)/dq)^T - d(H qd)/dq is skew; Y = d/dtheta [H qrdd + C qrd + G], with
C qrd by directional derivatives of H v = RNEA(q, 0, v) (below; equal to the matrix form above).

A declared armature (derive/joints.py) appends Ia_1..Ia_n to theta and diag(Ia) to H (constant:
C is unchanged), so tau and Y gain Ia_i qdd_i and the columns qrdd_i e_i.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .model import SpatialRobot


def _dm(M) -> ca.SX:
    return ca.SX(ca.DM(np.asarray(M, float)))


def _rodrigues(u: np.ndarray, q) -> ca.SX:
    """Rotation by q about the unit axis u: R = E + sin q [u]x + (1 - cos q) [u]x^2."""
    K = _dm([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    K2 = _dm(np.outer(u, u) - np.eye(3))
    return ca.SX.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * K2


def _motion(kind: str, u: np.ndarray, q) -> ca.SX:
    """M(q) as a 4x4 SX: about/along u."""
    T = ca.SX.eye(4)
    if kind == "revolute":
        if np.allclose(np.abs(u), [0, 0, 1]) and u[2] != 0:       # the DH case, sparse
            s = ca.sin(q) * float(np.sign(u[2]))
            T[0, 0], T[0, 1], T[1, 0], T[1, 1] = ca.cos(q), -s, s, ca.cos(q)
        else:
            T[:3, :3] = _rodrigues(u, q)
    else:
        T[:3, 3] = _dm(u) * q
    return T


def _cross(a, b):
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@dataclass
class Kinematics:
    R: list        # R_i: L_i axes in L_{i-1}
    p: list        # p_i: origin of L_i in L_{i-1}
    S: list        # (s_w, s_v) per joint, numeric (3,), (3,) in L_i
    T0: list       # 4x4 base -> L_i
    axes: list     # joint axis in the base frame (3,) and a point on it, per joint


def kinematics(robot: SpatialRobot, q) -> Kinematics:
    R, p, S, T0, axes = [], [], [], [], []
    T = ca.SX.eye(4)
    for i, j in enumerate(robot.joints):
        Tj = ca.mtimes(T, _dm(j.A))                    # the joint frame in the base frame
        axes.append((ca.mtimes(Tj[:3, :3], _dm(j.axis)), Tj[:3, 3]))
        Ti = ca.mtimes([_dm(j.A), _motion(j.kind, j.axis, q[i]), _dm(j.B)])
        R.append(Ti[:3, :3])
        p.append(Ti[:3, 3])
        RB, pB = j.B[:3, :3], j.B[:3, 3]
        if j.kind == "revolute":
            S.append((RB.T @ j.axis, RB.T @ np.cross(j.axis, pB)))
        else:
            S.append((np.zeros(3), RB.T @ j.axis))
        T = ca.mtimes(T, Ti)
        T0.append(T)
    return Kinematics(R, p, S, T0, axes)


def _inertia_times(th, w, v):
    """I [w; v] = [I_O w + h x v; m v - h x w] for one link's theta (10,)."""
    m, h = th[0], th[1:4]
    IO = ca.vertcat(ca.horzcat(th[4], th[5], th[6]), ca.horzcat(th[5], th[7], th[8]),
                    ca.horzcat(th[6], th[8], th[9]))
    return ca.mtimes(IO, w) + _cross(h, v), m * v - _cross(h, w)


def rnea(robot: SpatialRobot, kin: Kinematics, theta, qd, qdd, gravity: bool) -> ca.SX:
    """tau = H qdd + C qd + G (the gravity term when ``gravity``), by the recursion above."""
    n = robot.n
    zero = ca.SX.zeros(3)
    w, v = zero, zero
    aw, av = zero, (_dm(-robot.gravity) if gravity else zero)
    forces = []
    for i in range(n):
        Rt, pi = kin.R[i].T, kin.p[i]
        sw, sv = _dm(kin.S[i][0]), _dm(kin.S[i][1])
        w_new = ca.mtimes(Rt, w) + sw * qd[i]
        v_new = ca.mtimes(Rt, v + _cross(w, pi)) + sv * qd[i]
        aw_new = ca.mtimes(Rt, aw) + sw * qdd[i] + _cross(w_new, sw * qd[i])
        av_new = (ca.mtimes(Rt, av + _cross(aw, pi)) + sv * qdd[i]
                  + _cross(w_new, sv * qd[i]) + _cross(v_new, sw * qd[i]))
        w, v, aw, av = w_new, v_new, aw_new, av_new
        th = theta[10 * i:10 * i + 10]
        Ia_n, Ia_f = _inertia_times(th, aw, av)
        Iv_n, Iv_f = _inertia_times(th, w, v)
        forces.append([Ia_n + _cross(w, Iv_n) + _cross(v, Iv_f), Ia_f + _cross(w, Iv_f)])
    tau = [None] * n
    for i in reversed(range(n)):
        nf, ff = forces[i]
        tau[i] = ca.dot(_dm(kin.S[i][0]), nf) + ca.dot(_dm(kin.S[i][1]), ff)
        if i > 0:
            Rf = ca.mtimes(kin.R[i], ff)
            forces[i - 1][0] += ca.mtimes(kin.R[i], nf) + _cross(kin.p[i], Rf)
            forces[i - 1][1] += Rf
    return ca.vertcat(*tau)


def theta_of_parameters(n: int, p) -> ca.SX:
    """theta(p): per link m, m c, I_O = I_C + m (c^T c E - c c^T), p = (m, c, I_C (6)) per link."""
    out = []
    for i in range(n):
        m, c, I = p[10 * i], p[10 * i + 1:10 * i + 4], p[10 * i + 4:10 * i + 10]
        cx, cy, cz = c[0], c[1], c[2]
        out += [m, m * cx, m * cy, m * cz,
                I[0] + m * (cy * cy + cz * cz), I[1] - m * cx * cy, I[2] - m * cx * cz,
                I[3] + m * (cx * cx + cz * cz), I[4] - m * cy * cz, I[5] + m * (cx * cx + cy * cy)]
    return ca.vertcat(*out)


THETA_TEXT = ("m{i}", "m{i}*cx{i}", "m{i}*cy{i}", "m{i}*cz{i}", "Ixx{i} + m{i}*(cy{i}**2 + cz{i}**2)",
              "Ixy{i} - m{i}*cx{i}*cy{i}", "Ixz{i} - m{i}*cx{i}*cz{i}", "Iyy{i} + m{i}*(cx{i}**2 + cz{i}**2)",
              "Iyz{i} - m{i}*cy{i}*cz{i}", "Izz{i} + m{i}*(cx{i}**2 + cy{i}**2)")


@dataclass
class SpatialDynamics:
    """SX expressions over the symbols q, qd, qdd, qrd, qrdd, theta (10 n)."""
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    qrd: ca.SX
    qrdd: ca.SX
    theta: ca.SX
    H: ca.SX
    C: ca.SX
    G: ca.SX
    tau: ca.SX          # RNEA: H qdd + C qd + G
    Y: ca.SX            # (n, 10 n), free of theta
    pose: ca.SX         # 4x4 base -> tip (L_n)
    J: ca.SX            # 6 x n, [linear; angular] in the base frame
    Jdot: ca.SX


def derive_spatial(robot: SpatialRobot) -> SpatialDynamics:
    n = robot.n
    armature = robot.joint_terms.armature is not None
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    qrd, qrdd = ca.SX.sym("qrd", n), ca.SX.sym("qrdd", n)
    theta = ca.SX.sym("theta", 11 * n if armature else 10 * n)
    Ia = theta[10 * n:] if armature else ca.SX.zeros(n)
    kin = kinematics(robot, q)
    zero = ca.DM.zeros(n)
    H = ca.SX.zeros(n, n)
    for j in range(n):
        col = rnea(robot, kin, theta, zero, ca.DM(np.eye(n)[:, j]), gravity=False)
        for i in range(j, n):
            H[i, j] = col[i]
            H[j, i] = col[i]
    H = H + ca.diag(Ia)
    G = rnea(robot, kin, theta, zero, zero, gravity=True)
    tau = rnea(robot, kin, theta, qd, qdd, gravity=True) + Ia * qdd
    Hqd = ca.mtimes(H, qd)
    dHqd = ca.jacobian(Hqd, q)                                    # (d(H qd)/dq)_ik = dH_ij/dq_k qd_j
    Hdot = ca.reshape(ca.mtimes(ca.jacobian(ca.vec(H), q), qd), n, n)
    C = 0.5 * (Hdot + dHqd - dHqd.T)
    # The same H qrdd + C qrd + G without forming H or dH/dq: H v = RNEA(q, 0, v) without gravity,
    # and C qrd = 1/2 [D_q(H qrd)[qd] + D_q(H qd)[qrd] - grad_q(qrd^T H qd)] (the three terms of
    # the Christoffel sum), each a directional derivative of an O(n) graph: Y is 2.3x shorter.
    def Hv(v):
        return rnea(robot, kin, theta, zero, v, gravity=False)
    Hqrd, Hqd_r = Hv(qrd), Hv(qd)
    Cqrd = 0.5 * (ca.jtimes(Hqrd, q, qd) + ca.jtimes(Hqd_r, q, qrd) - ca.gradient(ca.dot(qrd, Hqd_r), q))
    tau_r = Hv(qrdd) + Ia * qrdd + Cqrd + G
    Y = ca.jacobian(tau_r, theta)
    pose = kin.T0[-1]
    tip = pose[:3, 3]
    cols = []
    for i, j in enumerate(robot.joints):
        z, o = kin.axes[i]
        cols.append(ca.vertcat(_cross(z, tip - o), z) if j.kind == "revolute" else ca.vertcat(z, ca.SX.zeros(3)))
    J = ca.horzcat(*cols)
    Jdot = ca.horzcat(*[ca.mtimes(ca.jacobian(J[:, i], q), qd) for i in range(n)])
    return SpatialDynamics(q, qd, qdd, qrd, qrdd, theta, H, C, G, tau, Y, pose, J, Jdot)
