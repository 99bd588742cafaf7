"""Dynamics of a spatial chain (derive/spatial/model.py) as CasADi SX graphs, on the kinematics of
derive/spatial/kinematics.py.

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

(R, p) = T(L_{i-1} -> L_i) = A M(q_i) B; S_i = (s_w, s_v) the joint's motion in L_i (constant).

H by the composite-rigid-body algorithm (derive/spatial/articulated.py; equal to the columns
RNEA(q, 0, e_j) without gravity, in fewer operations: the PUMA 560's H 927 -> 619, the panda's
1594 -> 757), its lower triangle mirrored (H == H^T exactly); G = RNEA(q, 0, 0); C from the
Christoffel symbols of H,
    C = 1/2 (Hdot + d(H qd)/dq - (d(H qd)/dq)^T),   Hdot = sum_k dH/dq_k qd_k
so Hdot - 2C = (d(H qd)/dq)^T - d(H qd)/dq is skew (differentiated from the CRBA graph: the
PUMA's C 3247 -> 1758 operations); Y = d/dtheta [H qrdd + C qrd + G], with H qrdd + C qrd + G by
a Newton-Euler recursion with the two velocities qd and qrd (reference_rnea; equal to the matrix
form above: the PUMA's Y 5499 operations by directional derivatives of RNEA graphs -> 3555, the
panda's 8563 -> 5385).

Forward dynamics (``forward_dynamics``): qdd with H qdd + C qd + G = tau_net by the
articulated-body algorithm, or by an LDL^T solve of the CRBA H with the bias C qd + G = RNEA(q, qd, 0),
whichever has fewer operations (the same function): the solve on the shipped arms and the 6- and
7-joint arms measured (docs/spatial.md), the ABA on a 12-joint chain (tests/spatial/test_crba_aba.py).

A declared armature (derive/joints.py) appends Ia_1..Ia_n to theta and diag(Ia) to H (constant:
C is unchanged), so tau and Y gain Ia_i qdd_i and the columns qrdd_i e_i.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .articulated import aba, crba, inertia_times
from .kinematics import Kinematics, cross, dm, force_to_parent, kinematics, motion_to_child
from .model import SpatialRobot


def rnea(robot: SpatialRobot, kin: Kinematics, theta, qd, qdd, gravity: bool) -> ca.SX:
    """tau = H qdd + C qd + G (the gravity term when ``gravity``), by the recursion above."""
    n = robot.n
    zero = ca.SX.zeros(3)
    w, v = zero, zero
    aw, av = zero, (dm(-robot.gravity) if gravity else zero)
    forces = []
    for i in range(n):
        sw, sv = dm(kin.S[i][0]), dm(kin.S[i][1])
        w_new, v_new = motion_to_child(w, v, kin.R[i], kin.p[i])
        w_new, v_new = w_new + sw * qd[i], v_new + sv * qd[i]
        aw_new, av_new = motion_to_child(aw, av, kin.R[i], kin.p[i])
        aw_new = aw_new + sw * qdd[i] + cross(w_new, sw * qd[i])
        av_new = av_new + sv * qdd[i] + cross(w_new, sv * qd[i]) + cross(v_new, sw * qd[i])
        w, v, aw, av = w_new, v_new, aw_new, av_new
        th = theta[10 * i:10 * i + 10]
        Ia_n, Ia_f = inertia_times(th, aw, av)
        Iv_n, Iv_f = inertia_times(th, w, v)
        forces.append([Ia_n + cross(w, Iv_n) + cross(v, Iv_f), Ia_f + cross(w, Iv_f)])
    return _joint_torques(kin, forces)


def reference_rnea(robot: SpatialRobot, kin: Kinematics, theta, qd, qrd, qrdd) -> ca.SX:
    """tau_r = H qrdd + C qrd + G with C the Christoffel C of H (the module's docstring), by one
    Newton-Euler recursion with two velocities: v_i of qd, v_r,i of qrd (Echeandia and Wensing,
    "Numerical methods to compute the Coriolis matrix and Christoffel symbols for rigid-body
    systems", J. Comput. Nonlinear Dynam. 2021: C = sum_i J_i^T (I_i Jdot_i + B(I_i, v_i) J_i)),

        v_r,i = X_i v_r,i-1 + S_i qrd_i,   a_r,i = X_i a_r,i-1 + S_i qrdd_i + v_i x_m S_i qrd_i
        f_i = I_i a_r,i + B(I_i, v_i) v_r,i,
        B(I, v) v_r = 1/2 [v x_f I v_r + v_r x_f I v - I (v x_m v_r)]

    (at qrd = qd it is the RNEA's I a + v x_f I v), tau_i = S_i^T f_i with f_{i-1} += X_i^T f_i."""
    n = robot.n
    zero = ca.SX.zeros(3)
    w = v = wr = vr = zero
    aw, av = zero, dm(-robot.gravity)
    forces = []
    for i in range(n):
        sw, sv = dm(kin.S[i][0]), dm(kin.S[i][1])
        R, p = kin.R[i], kin.p[i]
        w, v = motion_to_child(w, v, R, p)
        w, v = w + sw * qd[i], v + sv * qd[i]
        wr, vr = motion_to_child(wr, vr, R, p)
        wr, vr = wr + sw * qrd[i], vr + sv * qrd[i]
        aw, av = motion_to_child(aw, av, R, p)
        aw, av = aw + sw * qrdd[i] + cross(w, sw * qrd[i]), av + sv * qrdd[i] + cross(w, sv * qrd[i]) + cross(v, sw * qrd[i])
        th = theta[10 * i:10 * i + 10]
        # I (a_r - 1/2 v x_m v_r) + 1/2 (v x_f I v_r + v_r x_f I v),  [w; v] x_f [n; f] = [w x n + v x f; w x f]
        An, Af = inertia_times(th, aw - 0.5 * cross(w, wr), av - 0.5 * (cross(w, vr) + cross(v, wr)))
        Iv_n, Iv_f = inertia_times(th, w, v)
        Ir_n, Ir_f = inertia_times(th, wr, vr)
        forces.append([An + 0.5 * (cross(w, Ir_n) + cross(v, Ir_f) + cross(wr, Iv_n) + cross(vr, Iv_f)),
                       Af + 0.5 * (cross(w, Ir_f) + cross(wr, Iv_f))])
    return _joint_torques(kin, forces)


def _joint_torques(kin: Kinematics, forces: list) -> ca.SX:
    """tau_i = S_i^T f_i, the forces [n; f] of the links carried to the base (f_{i-1} += X_i^T f_i)."""
    n = len(forces)
    tau = [None] * n
    for i in reversed(range(n)):
        nf, ff = forces[i]
        tau[i] = ca.dot(dm(kin.S[i][0]), nf) + ca.dot(dm(kin.S[i][1]), ff)
        if i > 0:
            pn, pf = force_to_parent(nf, ff, kin.R[i], kin.p[i])
            forces[i - 1][0] += pn
            forces[i - 1][1] += pf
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
    tau_net: ca.SX      # symbol: the joint forces net of friction, tau - D qd - F(qd)
    qdd_forward: ca.SX  # qdd(q, qd, tau_net, theta): H qdd + C qd + G = tau_net
    forward_method: str         # "aba" or "crba_ldl", the shorter of the two
    forward_operations: dict    # SX operations of each method


def forward_dynamics(robot: SpatialRobot, kin: Kinematics, theta, H, q, qd, tau_net, Ia) -> tuple[ca.SX, str, dict]:
    """(qdd, method, operations): qdd with H qdd + C qd + G = tau_net by the articulated-body
    algorithm ("aba") or by an LDL^T solve of H with tau_net - RNEA(q, qd, 0) ("crba_ldl"), whichever
    graph has fewer operations (after ca.cse, over q, qd, tau_net, theta; a tie keeps the ABA).
    Both are exact: they differ by rounding only."""
    forms = {"aba": aba(kin, theta, qd, tau_net, Ia, robot.gravity)}
    Dl, LT, perm = ca.ldl(H)
    bias = rnea(robot, kin, theta, qd, ca.DM.zeros(robot.n), gravity=True)
    forms["crba_ldl"] = ca.ldl_solve(tau_net - bias, Dl, LT, perm)
    ops = {k: ca.Function("qdd", [q, qd, tau_net, theta], [ca.cse(e)]).n_instructions() for k, e in forms.items()}
    method = min(ops, key=ops.get)
    return forms[method], method, ops


def derive_spatial(robot: SpatialRobot) -> SpatialDynamics:
    n = robot.n
    armature = robot.joint_terms.armature is not None
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    qrd, qrdd = ca.SX.sym("qrd", n), ca.SX.sym("qrdd", n)
    theta = ca.SX.sym("theta", 11 * n if armature else 10 * n)
    Ia = theta[10 * n:] if armature else ca.SX.zeros(n)
    kin = kinematics(robot, q)
    zero = ca.DM.zeros(n)
    H = crba(kin, theta, n) + ca.diag(Ia)
    G = rnea(robot, kin, theta, zero, zero, gravity=True)
    tau = rnea(robot, kin, theta, qd, qdd, gravity=True) + Ia * qdd
    Hqd = ca.mtimes(H, qd)
    dHqd = ca.jacobian(Hqd, q)                                    # (d(H qd)/dq)_ik = dH_ij/dq_k qd_j
    Hdot = ca.reshape(ca.mtimes(ca.jacobian(ca.vec(H), q), qd), n, n)
    C = 0.5 * (Hdot + dHqd - dHqd.T)
    # The same H qrdd + C qrd + G without forming H or dH/dq: the two-velocity recursion below.
    tau_r = reference_rnea(robot, kin, theta, qd, qrd, qrdd) + Ia * qrdd
    Y = ca.jacobian(tau_r, theta)
    pose = kin.T0[-1]
    tip = pose[:3, 3]
    cols = []
    for i, j in enumerate(robot.joints):
        z, o = kin.axes[i]
        cols.append(ca.vertcat(cross(z, tip - o), z) if j.kind == "revolute" else ca.vertcat(z, ca.SX.zeros(3)))
    J = ca.horzcat(*cols)
    Jdot = ca.horzcat(*[ca.mtimes(ca.jacobian(J[:, i], q), qd) for i in range(n)])
    tau_net = ca.SX.sym("tau_net", n)
    qdd_forward, method, ops = forward_dynamics(robot, kin, theta, H, q, qd, tau_net, Ia)
    return SpatialDynamics(q, qd, qdd, qrd, qrdd, theta, H, C, G, tau, Y, pose, J, Jdot, tau_net, qdd_forward,
                           method, ops)
