"""The controllers' laws as their certificates and equations state them, in plain NumPy, for the
conformance test (tests/test_conformance.py): written from docs/design.md §3 (corrected
equations), the certificates of generated/rr/certificates.json (derive/certificates/) and the
paper's eqs. 1, 6-7, 24-25, 27 and Table II -- never by calling a law under test or its CasADi
helpers.  They read only the controllers' public fields (K_P, K_D, lam, Gamma, friction, the
belief `model` as a Robot, gamma, Q, the PID blocks' Kp Ki Kd N, the reference model's a_m1
a_m0 b_m, the wrapped `inner` and the `parts` of a sum) and the robot's numeric H, C, G, D, Y.

Each law: (controller, t, q, qd, xc, sig) -> (tau (n,), xc_dot (n_states,)); sig holds the
reference's signals as flat arrays (q_d, qd_d, qdd_d, or the pulse command r).  The small
pieces (sliding, pid_block, reference_model_ydd, lyapunov_P, ...) are module functions so that a
test can replace one by a broken variant and see the comparison fail.
"""
from __future__ import annotations

import numpy as np

from rrarm.control import PD, PID, ComputedTorque, ForceControl, LinearMRAC, ModelReference, OperationalSpace, SlotineLi, Sum
from rrarm.model.arm import as_robot

# Table II of the paper: error -> (K_p, K_I, K_D, N) of eq. 27, typed from the paper.
TABLE_II_PAPER = {"q1": (-37.81, -78.28, -4.541, 974.0), "q2": (-32.93, -67.78, -3.955, 921.0),
                  "qd1": (-2.00, -315.0, 0.0, 100.0), "qd2": (-1.882, -98.42, 0.0, 100.0)}
# eq. 24: W_m = 1 / (s^2 + 8 s + 25) as (a_m1, a_m0, b_m) of b_m / (s^2 + a_m1 s + a_m0).
EQ24 = (8.0, 25.0, 1.0)
B_COMPANION = np.array([0.0, 1.0])      # b of the companion forms of eqs. 24-25 (input on ydd)


def _m(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _robot(c):
    return as_robot(c.model)


# -- pieces ------------------------------------------------------------------------------------
def errors(q, qd, sig):
    # e = q - q_d, edot = qd - qd_d  (docs/design.md §2)
    return q - sig["q_d"], qd - sig["qd_d"]


def sliding(lam, q, qd, sig):
    # docs/design.md §3: s = edot + lambda e, qrd = qd_d - lambda e, qrdd = qdd_d - lambda edot
    e, edot = errors(q, qd, sig)
    return edot + lam @ e, sig["qd_d"] - lam @ e, sig["qdd_d"] - lam @ edot


def adaptation(Gamma, Y, s):
    # eq. 7 corrected: theta_hat_dot = -Gamma Y^T s
    return -Gamma @ (Y.T @ s)


def pid_block(Kp, Ki, Kd, N, x, z_int, z_filt):
    # eq. 27: C(s) = Kp + Ki / s + Kd N / (1 + N / s) = Kp + Ki / s + Kd N s / (s + N) on the error x.
    # States: z_int = x / s, z_filt = N / (s + N) x (x low-passed); then N s / (s + N) x = N (x - z_filt):
    #   u = Kp x + Ki z_int + Kd N (x - z_filt),   z_int' = x,   z_filt' = N (x - z_filt)
    return Kp * x + Ki * z_int + Kd * N * (x - z_filt), x, N * (x - z_filt)


def reference_model_ydd(a_m1, a_m0, b_m, y, yd, r):
    # eq. 24 per joint, W_m = b_m / (s^2 + a_m1 s + a_m0):  ydd_m = -a_m1 yd_m - a_m0 y_m + b_m r
    return -a_m1 * yd - a_m0 * y + b_m * r


def lyapunov_P(A, Q):
    # A^T P + P A = -Q by vectorisation (column-major vec): (I (x) A^T + A^T (x) I) vec P = -vec Q
    k = A.shape[0]
    M = np.kron(np.eye(k), A.T) + np.kron(A.T, np.eye(k))
    P = np.linalg.solve(M, -Q.flatten(order="F")).reshape((k, k), order="F")
    return (P + P.T) / 2


# -- the laws ----------------------------------------------------------------------------------
def pd(c, t, q, qd, xc, sig):
    # eq. 1 (sign of docs/design.md §3), certificates pd_uncompensated / pd_gravity_compensated:
    #   tau = -K_P e - K_D qd (+ G(q) with gravity compensation)
    tau = -_m(c.K_P) @ (q - sig["q_d"]) - _m(c.K_D) @ qd
    return (tau + _robot(c).G(q) if c.gravity_compensation else tau), np.zeros(0)


def computed_torque(c, t, q, qd, xc, sig):
    # VI.B, certificate computed_torque: tau = H (qdd_d - K_D edot - K_P e) + C qd + D qd + G
    r = _robot(c)
    e, edot = errors(q, qd, sig)
    v = sig["qdd_d"] - _m(c.K_D) @ edot - _m(c.K_P) @ e
    return r.H(q) @ v + r.C(q, qd) @ qd + r.D @ qd + r.G(q), np.zeros(0)


def slotine_li(c, t, q, qd, xc, sig):
    # eqs. 6-7 corrected, certificates adaptive_joint_space (theta of eq. 22 + d1..dn, Y theta =
    # H qrdd + C qrd + G + D qrd) and adaptive_joint_space_no_friction (Y theta = H qrdd + C qrd + G):
    #   tau = Y(q, qd, qrd, qrdd) theta_hat - K_D s,   theta_hat_dot = -Gamma Y^T s
    s, qrd, qrdd = sliding(_m(c.lam), q, qd, sig)
    r = _robot(c)
    Y = (r.Y_friction if c.friction else r.Y)(q, qd, qrd, qrdd)
    return Y @ xc - _m(c.K_D) @ s, adaptation(_m(c.Gamma), Y, s)


def linear_mrac(c, t, q, qd, xc, sig, W_m=None):
    # VI.C, certificate linear_mrac, per joint j (one copy of eq. 25 each):
    #   x = (q_j, qd_j), x_m = (q_dj, qd_dj) the reference model's state, e = x - x_m, phi = (x, r_j)
    #   u_j = k_j^T phi, k_j = (k_x1, k_x2, k_r),   k_j_dot = -gamma phi e^T P b,   b = (0, 1)
    #   A_m = [[0, 1], [-a_m0, -a_m1]] (W_m of eq. 24, companion form),  A_m^T P + P A_m = -Q
    # W_m: (a_m1, a_m0) of the reference model the law runs in (default the law's own fields).
    a_m1, a_m0 = W_m if W_m is not None else (c.a_m1, c.a_m0)
    P = lyapunov_P(np.array([[0.0, 1.0], [-a_m0, -a_m1]]), _m(c.Q))
    n = len(q)
    tau, k_dot = np.zeros(n), []
    for j in range(n):
        k = xc[3 * j:3 * j + 3]
        x, x_m = np.array([q[j], qd[j]]), np.array([sig["q_d"][j], sig["qd_d"][j]])
        phi = np.array([q[j], qd[j], sig["r"][j]])
        tau[j] = k @ phi
        k_dot.append(-float(c.gamma) * phi * ((x - x_m) @ P @ B_COMPANION))
    return tau, np.concatenate(k_dot)


def pid(c, t, q, qd, xc, sig):
    # eq. 27 with Table II's blocks: block q<i> on e_i = q_i - q_di, block qd<i> on edot_i = qd_i - qd_di,
    # joint i's torque the sum of its two blocks; states per block (integrator, filter) in the order
    # q1..qn, qd1..qdn (the state names pid_<block>_int, pid_<block>_filt)
    n = len(q)
    e, edot = errors(q, qd, sig)
    tau, xc_dot = np.zeros(n), []
    for k, (name, x) in enumerate([(f"q{i + 1}", e[i]) for i in range(n)] +
                                  [(f"qd{i + 1}", edot[i]) for i in range(n)]):
        b = c.blocks[name]
        u, z_int_dot, z_filt_dot = pid_block(float(b.Kp), float(b.Ki), float(b.Kd), float(b.N),
                                             x, xc[2 * k], xc[2 * k + 1])
        tau[k % n] += u
        xc_dot += [z_int_dot, z_filt_dot]
    return tau, np.array(xc_dot)


def parallel(c, t, q, qd, xc, sig, W_m=None):
    # hybrid (VII.B, Fig. 8), certificates hybrid_adaptive_pid / hybrid_linear_mrac_pid:
    #   tau = tau_law + u_pid, the parts' states stacked in order; the same references for all
    tau, dots, k = np.zeros(len(q)), [], 0
    for part in c.parts:
        tau_p, dot_p = law_of(part)(part, t, q, qd, xc[k:k + part.n_states], sig, **_wm(part, W_m))
        tau, k = tau + tau_p, k + part.n_states
        dots.append(np.asarray(dot_p, float).ravel())
    assert k == len(xc), (k, len(xc))
    return tau, np.concatenate(dots)


def model_reference(c, t, q, qd, xc, sig):
    # Fig. 3 / eq. 24: one W_m = b_m / (s^2 + a_m1 s + a_m0) per joint, driven by the command r:
    #   xc = (y_m (n), yd_m (n), inner states),  ydd_m = -a_m1 yd_m - a_m0 y_m + b_m r
    #   the inner law tracks q_d = y_m, qd_d = yd_m, qdd_d = ydd_m (and still sees r);
    #   xc_dot = (yd_m, ydd_m, inner's)
    n, W = len(q), c.model
    y, yd = xc[:n], xc[n:2 * n]
    ydd = reference_model_ydd(float(W.a_m1), float(W.a_m0), float(W.b_m), y, yd, sig["r"])
    inner_sig = {**sig, "q_d": y, "qd_d": yd, "qdd_d": ydd}
    tau, inner_dot = law_of(c.inner)(c.inner, t, q, qd, xc[2 * n:], inner_sig,
                                     **_wm(c.inner, (float(W.a_m1), float(W.a_m0))))
    return tau, np.concatenate([yd, ydd, np.asarray(inner_dot, float).ravel()])


# -- task space (certificates adaptive_operational_space, adaptive_force_wall, adaptive_force*) ------------
def task_reference(c, sig):
    # x_d = (tip path, phi_d held) on robots whose task coordinates are (x, y, phi) (docs/design.md §6)
    x_d, xd_d, xdd_d = _m(sig["x_d"]), _m(sig["xd_d"]), _m(sig["xdd_d"])
    if c.phi_d is None:
        return x_d, xd_d, xdd_d
    return np.append(x_d, c.phi_d), np.append(xd_d, 0.0), np.append(xdd_d, 0.0)


def task_regressor(r, q, qd, xrd, xrdd, Jinv):
    # eq. 13 through tau = J^T F: Y_x = J^-T Y(q, qd, J^-1 xrd, J^-1 (xrdd - Jdot J^-1 xrd)); for rr the
    # closed form Y_x theta = M_x xrdd + V_x xrd + G_x derived symbolically (rrarm_rr_Yx) where regular
    if r.has("Yx") and np.allclose(Jinv @ r.task_J(q), np.eye(r.n), atol=1e-12):
        return r.Yx(q, qd, xrd, xrdd)
    qrd = Jinv @ xrd
    return Jinv.T @ r.Y(q, qd, qrd, Jinv @ (xrdd - r.task_Jdot(q, qd) @ qrd))


def task_law(c, q, qd, theta_hat, x_d, xd_d, xdd_d):
    # eqs. 12-14 (corrected signs): s_x = xd_e + lam x_e, xrd = xd_d - lam x_e, xrdd = xdd_d - lam xd_e,
    #   F = Y_x theta_hat - K_D s_x, theta_hat_dot = -Gamma Y_x^T s_x; inside the band w = |det J| / scale
    #   < w0: J^-1 -> J^T (J J^T + mu^2 I)^-1, mu^2 = mu_max^2 (1 - (w / w0)^2), adaptation held
    r = _robot(c)
    lam = _m(c.lam)
    J = r.task_J(q)
    x_e, xd_e = r.task_x(q) - x_d, J @ qd - xd_d
    s = xd_e + lam @ x_e
    xrd, xrdd = xd_d - lam @ x_e, xdd_d - lam @ xd_e
    scale = r.manifest["task"]["det_scale"]          # a number (spatial robots) or lengths whose product it is
    scale = scale if isinstance(scale, (int, float)) else np.prod([r.parameters[k] for k in scale])
    w = abs(np.linalg.det(J)) / scale
    d = c.damping
    mu2 = d.mu_max**2 * (1 - (w / d.w0) ** 2) if w < d.w0 else 0.0
    Jinv = J.T @ np.linalg.inv(J @ J.T + mu2 * np.eye(r.n)) if mu2 > 0 else np.linalg.inv(J)
    Yx = task_regressor(r, q, qd, xrd, xrdd, Jinv)
    F = Yx @ theta_hat - _m(c.K_D) @ s
    return F, (np.zeros(len(theta_hat)) if mu2 > 0 else adaptation(_m(c.Gamma), Yx, s)), J


def operational_space(c, t, q, qd, xc, sig):
    # certificate adaptive_operational_space: tau = J^T F
    if getattr(c, "orientation_d", None) is not None:
        return pose_law(c, q, qd, xc, _m(sig["x_d"]), _m(sig["xd_d"]), _m(sig["xdd_d"]))
    F, theta_hat_dot, J = task_law(c, q, qd, xc, *task_reference(c, sig))
    return J.T @ F, theta_hat_dot


def _quaternion(R):
    # unit quaternion (eta, eps) of a rotation matrix with eta >= 0 (Siciliano et al., eq. 2.30):
    #   eta = 1/2 sqrt(1 + r11 + r22 + r33), eps_x = 1/2 sgn(r32 - r23) sqrt(r11 - r22 - r33 + 1), ...
    eta = 0.5 * np.sqrt(max(1 + np.trace(R), 0.0))
    d = np.diag(R)
    mag = 0.5 * np.sqrt(np.maximum([d[0] - d[1] - d[2] + 1, d[1] - d[0] - d[2] + 1, d[2] - d[0] - d[1] + 1], 0))
    sgn = np.sign([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return eta, sgn * mag


def pose_law(c, q, qd, theta_hat, p_d, v_d, a_d):
    # the tip pose of a 6-joint spatial robot (rrarm.control.pose): R_d = exp(S(orientation_d)) held,
    #   e_p = p - p_d, (eta, e_o) = quaternion of R R_d^T, v, omega = J qd,
    #   s = [v - v_d + lam_p.. ; omega + ..] = J qd - xr, xr = [v_d; 0] - lam [e_p; e_o],
    #   a_r = [a_d; 0] - lam [v - v_d; 1/2 (eta I - S(e_o)) omega],
    #   qrd = J^-1 xr, qrdd = J^-1 (a_r - Jdot qrd), tau = Y(q, qd, qrd, qrdd) theta_hat - J^T K_D s,
    #   theta_hat_dot = -Gamma Y^T J^-1 s (= -Gamma Y_x^T s, Y_x = J^-T Y); damped inverse and adaptation held
    #   inside w < w0 as task_law
    r = _robot(c)
    lam = _m(c.lam)
    T, J, Jdot = r.pose(q), r.task_J(q), r.task_Jdot(q, qd)
    r_d = _m(c.orientation_d)
    angle = np.linalg.norm(r_d)
    K = np.array([[0, -r_d[2], r_d[1]], [r_d[2], 0, -r_d[0]], [-r_d[1], r_d[0], 0]]) / (angle or 1.0)
    R_d = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    eta, e_o = _quaternion(T[:3, :3] @ R_d.T)
    xd = J @ qd
    e = np.concatenate([T[:3, 3] - p_d, e_o])
    S = np.array([[0, -e_o[2], e_o[1]], [e_o[2], 0, -e_o[0]], [-e_o[1], e_o[0], 0]])
    edot = np.concatenate([xd[:3] - v_d, 0.5 * (eta * np.eye(3) - S) @ xd[3:]])
    xr = np.concatenate([v_d, np.zeros(3)]) - lam @ e
    a_r = np.concatenate([a_d, np.zeros(3)]) - lam @ edot
    s = xd - xr
    w = abs(np.linalg.det(J)) / float(r.manifest["task"]["det_scale"])
    d = c.damping
    mu2 = d.mu_max**2 * (1 - (w / d.w0) ** 2) if w < d.w0 else 0.0
    Jinv = J.T @ np.linalg.inv(J @ J.T + mu2 * np.eye(6)) if mu2 > 0 else np.linalg.inv(J)
    qrd = Jinv @ xr
    Y = r.Y(q, qd, qrd, Jinv @ (a_r - Jdot @ qrd))
    # tau = J^T F, F = J#^T Y theta_hat - K_D s: = Y theta_hat - J^T K_D s where J# = J^-1
    tau = J.T @ (Jinv.T @ Y @ theta_hat - _m(c.K_D) @ s)
    return tau, (np.zeros(len(theta_hat)) if mu2 > 0 else adaptation(_m(c.Gamma), Jinv.T @ Y, s))


def force(c, t, q, qd, xc, sig):
    k = c.k_e
    lam, K_D, gamma = (float(_m(v).ravel()[0]) for v in (c.lam, c.K_D, c.Gamma))
    if k is None:
        # certificate adaptive_force_unknown_stiffness, on z = f_e (a = m / k_e): s = zdot_e + lam z_e,
        #   f = a_hat zrdd + z - K_D s, a_hat_dot = -gamma zrdd s
        z_e, zd_e = sig["f_e"] - sig["f_d"], sig["fd_e"] - sig["fd_d"]
        s, zrdd = zd_e + lam * z_e, sig["fdd_d"] - lam * zd_e
        f = xc[0] * zrdd + sig["f_e"] - K_D * s
        return np.array([f.item(), 0.0]), np.array([-gamma * (zrdd * s).item()])
    x_d, xd_d, xdd_d = sig["f_d"] / k, sig["fd_d"] / k, sig["fdd_d"] / k     # f_e = k_e x (eq. 16)
    if c.wall_x is None:
        # certificate adaptive_force, eqs. 16-18: f = m_hat xrdd + k_e x - K_D s, m_hat_dot = -gamma xrdd s
        s = (qd[0] - xd_d) + lam * (q[0] - x_d)
        xrdd = xdd_d - lam * (qd[0] - xd_d)
        f = xc[0] * xrdd + k * q[0] - K_D * s
        return np.array([f.item(), 0.0]), np.array([-gamma * (xrdd * s).item()])
    # certificate adaptive_force_wall: x_d = (wall_x + f_d / k_e, y_d[, phi_d]); F + (k_e (x - wall_x)^+, 0..)
    tip = {"x_d": np.array([c.wall_x + x_d.item(), sig["y_d"].item()]),
           "xd_d": np.array([xd_d.item(), 0.0]), "xdd_d": np.array([xdd_d.item(), 0.0])}
    F, theta_hat_dot, J = task_law(c, q, qd, xc, *task_reference(c, tip))
    F[0] += k * max(0.0, _robot(c).task_x(q)[0] - c.wall_x)
    return J.T @ F, theta_hat_dot


def _wm(part, W_m) -> dict:
    """The reference model's (a_m1, a_m0) for the laws whose equations use A_m."""
    return {"W_m": W_m} if isinstance(part, (LinearMRAC, Sum)) and W_m is not None else {}


LAWS = [(PD, pd), (ComputedTorque, computed_torque), (SlotineLi, slotine_li), (LinearMRAC, linear_mrac),
        (PID, pid), (Sum, parallel), (ModelReference, model_reference), (OperationalSpace, operational_space),
        (ForceControl, force)]

# the registered controller kinds (the scenario's `type:`) and their certified laws; mrac, pid and
# hybrid are built as a ModelReference around SlotineLi / LinearMRAC / PID / a Sum of them.
KINDS = {"pd": pd, "computed_torque": computed_torque, "adaptive": slotine_li, "mrac": model_reference,
         "pid": model_reference, "hybrid": model_reference, "opspace": operational_space, "force": force}


def law_of(c):
    """The certified law of a built controller, by its class; LookupError when there is none."""
    for cls, law in LAWS:
        if type(c) is cls:
            return law
    raise LookupError(f"no certified law for {type(c).__name__}")


def certified(c, t, q, qd, xc, sig):
    """(tau, xc_dot) of the certified law of controller c, flat arrays."""
    tau, xc_dot = law_of(c)(c, t, np.asarray(q, float), np.asarray(qd, float), np.asarray(xc, float), sig)
    return np.asarray(tau, float).ravel(), np.asarray(xc_dot, float).ravel()
