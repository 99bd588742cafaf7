"""Operational-space control of the tip pose (position and orientation) of a 6-joint spatial robot:
the orientation error and its rate, which rrarm.control.opspace's law uses in place of the planar
task coordinates when the manifest's task has an `orientation` (derive/spatial/task.py).

Orientation error (Siciliano et al., Robotics, §3.7.3): the desired orientation R_d is fixed (the
controller's ``orientation_d``, a rotation vector in the base frame), the tip's is R = R(q) (the
generated `pose`).  The error rotation R_e = R R_d^T has the unit quaternion (eta, eps), eta =
cos(angle / 2) >= 0 (the sign of the quaternion is fixed so), and

    e_o = eps = vee(R_e - R_e^T) / (4 eta),     eta = 1/2 sqrt(1 + tr R_e)

(vee the vector of a skew matrix).  With omega = J_w qd the tip's angular velocity in the base frame
and omega_d = 0, Rdot_e = S(omega - omega_d) R_e, and the quaternion kinematics give

    d e_o / dt = E (omega - omega_d),   E = 1/2 (eta I - S(e_o))           (S(a) b = a x b)

The law (x = [p; e_o], x_d = [p_d; 0], J = [J_v; J_w] the 6 x 6 geometric Jacobian in the base
frame, pose(q) the tip's 4 x 4 pose; the reference gives p_d, v_d, a_d as x_d, xd_d, xdd_d; the
notation of law blocks: docs/design.md §3):

```law OperationalSpace if orientation_d is not None
J = J(q)
T = pose(q)
R_e = T[0:3, 0:3] @ exp(S(orientation_d))^T        # R R_d^T, R_d held
eta = sqrt(1 + trace(R_e)) / 2
e_o = vee(R_e - R_e^T) / (4 * eta)                 # the vector part of R_e's quaternion, eta >= 0
E = (eta * I - S(e_o)) / 2                         # d e_o / dt = E (omega - omega_d), omega_d = 0
xd = J @ qd                                        # [v; omega]
e = stack(T[0:3, 3] - x_d, e_o)
edot = stack(xd[0:3] - xd_d, E @ xd[3:6])
xr = stack(xd_d, 0 * e_o) - lam @ e                # [v_d - lam_p e_p; omega_d - lam_o e_o] for a block lam
a_r = stack(xdd_d, 0 * e_o) - lam @ edot           # d xr / dt along the motion
s = xd - xr
w = abs(det(J)) / det_scale
mu2 = mu_max^2 * (1 - (w / w0)^2) if w < w0 else 0
J_inv = J^T @ (J @ J^T + mu2 * I)^-1               # J^-1 outside the band w < w0
qrd = J_inv @ xr
qrdd = J_inv @ (a_r - Jdot(q, qd) @ qrd)
Y = Y(q, qd, qrd, qrdd)
tau = J^T @ (J_inv^T @ Y @ theta_hat - K_D @ s)    # J^T F = Y theta_hat - J^T K_D s outside the band
theta_hat_dot = -Gamma @ Y^T @ J_inv @ s if mu2 == 0 else 0 * theta_hat
```

(lam a 6 x 6 gain, usually diag(lam_p I, lam_o I)).  Outside the band the adaptation is
theta_hat_dot = -Gamma Y^T J^-1 s: the law of rrarm.control.opspace, -Gamma Y_x^T s with
Y_x = J^-T Y, which the argument below needs (s_q = J^-1 s).  Because a_r is the exact time derivative of xr
along the motion, qrdd = d/dt (J^-1 xr) = J^-1 (a_r - Jdot J^-1 xr) is the exact derivative of qrd,
and the joint-space argument of docs/design.md §3 holds with s_q = qd - qrd = J^-1 s: the plant gives
H s_q_dot + C s_q = Y theta_tilde - J^T K_D J s_q, and with

    V = 1/2 (s_q^T H s_q + theta_tilde^T Gamma^-1 theta_tilde)
    Vdot = -s_q^T J^T K_D J s_q + 1/2 s_q^T (Hdot - 2C) s_q = -s^T K_D s  <= 0

(no joint friction in the plant, as the planar law).  So s -> 0, and then e_p -> 0 and e_o -> 0: on
s = 0, e_o_dot = -lam_o E e_o, and d|e_o|^2/dt = -lam_o eta |e_o|^2 (S(e_o) e_o = 0), which decreases
while eta > 0 (an orientation error below 180 degrees).  The argument needs det J != 0 along the
motion (the PUMA's wrist: q5 != 0); inside the damping band the law is the damped one of
rrarm.control.opspace (adaptation held).  tests/spatial/test_spatial_pose.py verifies Vdot = -s^T K_D s
along the true plant and qrdd = d/dt qrd by finite differences along a simulated motion.
"""
from __future__ import annotations

import casadi as ca

from rrarm.control.base import as_ca
from rrarm.model.rotations import rotation_matrix, rotation_vector  # noqa: F401  (the law's API)

ETA_FLOOR = 1e-9       # eta -> 0 is a 180-degree error, where e_o is not defined: kept finite there


def skew(a):
    """S(a): S(a) b = a x b."""
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]), ca.horzcat(-a[1], a[0], 0))


def orientation_error(R, R_d):
    """(e_o, eta): the vector part and the scalar part (>= 0) of the quaternion of R R_d^T."""
    R_e = ca.mtimes(R, as_ca(R_d).T)          # R_d: numbers, or symbols in the compiled loop
    eta = 0.5 * ca.sqrt(ca.fmax(1 + ca.trace(R_e), 0))
    W = R_e - R_e.T
    e_o = ca.vertcat(W[2, 1], W[0, 2], W[1, 0]) / (4 * ca.fmax(eta, ETA_FLOOR))
    return e_o, eta


def error_rate_matrix(e_o, eta):
    """E = 1/2 (eta I - S(e_o)): d e_o / dt = E (omega - omega_d)."""
    return 0.5 * (eta * ca.DM.eye(3) - skew(e_o))


def pose_coordinates(functions, q, p, R_d):
    """(x, E): x = [p_tip; e_o] of the law, E the rate matrix of e_o (module docstring)."""
    T = functions.pose(q, p)
    e_o, eta = orientation_error(T[:3, :3], R_d)
    return ca.vertcat(T[:3, 3], e_o), error_rate_matrix(e_o, eta)
