"""The pieces of the controllers' certified laws: the laws as their certificates and equations
state them, in plain NumPy, written from docs/design.md §3 (corrected equations), the certificates
of generated/rr/certificates.json (derive/certificates/) and the paper's eqs. 1, 6-7, 12-18, 24-25,
27 -- never by calling a compiled law or its CasADi helpers.  Each controller module writes its
law from these pieces beside its CasADi law and names it in its registry entry (`certified_law`)
and on its class (`certified_law`, for the laws that wrap others: model reference, sum); the
conformance tests (tests/test_conformance.py) compare the compiled laws with them.

A certified law: (controller, t, q, qd, xc, sig) -> (tau (n,), xc_dot (n_states,)); sig holds the
reference's signals as flat arrays (q_d, qd_d, qdd_d, the pulse command r, x_d, f_d, ...).  It
reads only the controllers' public fields and the robot's numeric H, C, G, D, Y, task_x, task_J.
The laws call the pieces as attributes of this module (``certified.sliding(...)``), so that a test
can replace one by a broken variant and see the comparison fail.
"""
from __future__ import annotations

import inspect

import numpy as np

B_COMPANION = np.array([0.0, 1.0])      # b of the companion forms of eqs. 24-25 (input on ydd)


def m(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def robot(c):
    """The controller's belief as a rrarm.Robot (its numeric H, C, G, Y)."""
    from rrarm.model.arm import as_robot
    return as_robot(c.model)


def law_of(c):
    """The certified law of a built law object: its class's `certified_law`; LookupError when none."""
    law = getattr(type(c), "certified_law", None)
    if law is None:
        raise LookupError(f"no certified law for {type(c).__name__}")
    return law


def call(law, c, t, q, qd, xc, sig, W_m=None):
    """law(c, ...), with the reference model's (a_m1, a_m0) for the laws whose equations use A_m."""
    if W_m is not None and "W_m" in inspect.signature(law).parameters:
        return law(c, t, q, qd, xc, sig, W_m=W_m)
    return law(c, t, q, qd, xc, sig)


# -- joint space --------------------------------------------------------------------------------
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


# -- task space (certificates adaptive_operational_space, adaptive_force_wall) ----------------------
def task_reference(c, sig):
    # x_d = (tip path, phi_d held) on robots whose task coordinates are (x, y, phi) (docs/design.md §6)
    x_d, xd_d, xdd_d = m(sig["x_d"]), m(sig["xd_d"]), m(sig["xdd_d"])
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


def damped(c, r, J):
    # the singularity band (docs/design.md §6): w = |det J| / scale < w0 -> J^-1 replaced by
    # J^T (J J^T + mu^2 I)^-1, mu^2 = mu_max^2 (1 - (w / w0)^2); returns (J#, mu^2)
    scale = r.manifest["task"]["det_scale"]          # a number (spatial robots) or lengths whose product it is
    scale = scale if isinstance(scale, (int, float)) else np.prod([r.parameters[k] for k in scale])
    w = abs(np.linalg.det(J)) / scale
    d = c.damping
    mu2 = d.mu_max**2 * (1 - (w / d.w0) ** 2) if w < d.w0 else 0.0
    n = J.shape[0]
    return (J.T @ np.linalg.inv(J @ J.T + mu2 * np.eye(n)) if mu2 > 0 else np.linalg.inv(J)), mu2


def task_law(c, q, qd, theta_hat, x_d, xd_d, xdd_d):
    # eqs. 12-14 (corrected signs): s_x = xd_e + lam x_e, xrd = xd_d - lam x_e, xrdd = xdd_d - lam xd_e,
    #   F = Y_x theta_hat - K_D s_x, theta_hat_dot = -Gamma Y_x^T s_x; adaptation held inside the band
    r = robot(c)
    lam = m(c.lam)
    J = r.task_J(q)
    x_e, xd_e = r.task_x(q) - x_d, J @ qd - xd_d
    s = xd_e + lam @ x_e
    xrd, xrdd = xd_d - lam @ x_e, xdd_d - lam @ xd_e
    Jinv, mu2 = damped(c, r, J)
    Yx = task_regressor(r, q, qd, xrd, xrdd, Jinv)
    F = Yx @ theta_hat - m(c.K_D) @ s
    return F, (np.zeros(len(theta_hat)) if mu2 > 0 else adaptation(m(c.Gamma), Yx, s)), J


def quaternion(R):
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
    #   s = J qd - xr, xr = [v_d; 0] - lam [e_p; e_o], a_r = [a_d; 0] - lam [v - v_d; 1/2 (eta I - S(e_o)) omega],
    #   qrd = J^-1 xr, qrdd = J^-1 (a_r - Jdot qrd), tau = Y(q, qd, qrd, qrdd) theta_hat - J^T K_D s,
    #   theta_hat_dot = -Gamma Y^T J^-1 s; damped inverse and adaptation held inside w < w0 as task_law
    r = robot(c)
    lam = m(c.lam)
    T, J, Jdot = r.pose(q), r.task_J(q), r.task_Jdot(q, qd)
    r_d = m(c.orientation_d)
    angle = np.linalg.norm(r_d)
    K = np.array([[0, -r_d[2], r_d[1]], [r_d[2], 0, -r_d[0]], [-r_d[1], r_d[0], 0]]) / (angle or 1.0)
    R_d = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    eta, e_o = quaternion(T[:3, :3] @ R_d.T)
    xd = J @ qd
    e = np.concatenate([T[:3, 3] - p_d, e_o])
    S = np.array([[0, -e_o[2], e_o[1]], [e_o[2], 0, -e_o[0]], [-e_o[1], e_o[0], 0]])
    edot = np.concatenate([xd[:3] - v_d, 0.5 * (eta * np.eye(3) - S) @ xd[3:]])
    xr = np.concatenate([v_d, np.zeros(3)]) - lam @ e
    a_r = np.concatenate([a_d, np.zeros(3)]) - lam @ edot
    s = xd - xr
    Jinv, mu2 = damped(c, r, J)
    qrd = Jinv @ xr
    Y = r.Y(q, qd, qrd, Jinv @ (a_r - Jdot @ qrd))
    # tau = J^T F, F = J#^T Y theta_hat - K_D s: = Y theta_hat - J^T K_D s where J# = J^-1
    tau = J.T @ (Jinv.T @ Y @ theta_hat - m(c.K_D) @ s)
    return tau, (np.zeros(len(theta_hat)) if mu2 > 0 else adaptation(m(c.Gamma), Jinv.T @ Y, s))
