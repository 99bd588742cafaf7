"""The linear systems of paper sections VI.C and VII, as python-control objects.

Per joint the paper replaces the arm by the linear plant G_p (eq. 25) and asks it to follow the
reference model W_m (eq. 24), both in controllable companion form with state (position, velocity):

    W_m = 1 / (s^2 + 8 s + 25):  x_m_dot = A_m x_m + b r,   y_m = c x_m     (eq. 24)
    G_p = 1 / (s^2 + 3 s + 25):  x_dot   = A_p x   + b u,   y   = c x       (eq. 25)
    A_m = [[0, 1], [-25, -8]],  A_p = [[0, 1], [-25, -3]],  b = [0, 1]^T,  c = [1, 0]

The state-feedback MRAC u = k_x^T x + k_r r matches the model at k_x* = (0, -5), k_r* = 1
(A_p + b k_x*^T = A_m); with e = x - x_m, phi = (x, r), theta_tilde = (k_x - k_x*, k_r - k_r*):

    e_dot = A_m e + b v,   v = theta_tilde^T phi,   k_dot = -gamma phi eps,   eps = b^T P e,

with A_m^T P + P A_m = -Q. `mrac_error_block` is the v -> eps block; `hybrid_error_model` is the
same block once the PID of paper VII.B (eq. 27, Table II) is added to u.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

from rrarm.control.lyapunov import lyapunov_P
from rrarm.control.pid import TABLE_II as _PID_TABLE
from rrarm.control.pid import PIDBlock

__all__ = [
    "A_m",
    "A_p",
    "JointPID",
    "PIDGains",
    "TABLE_II",
    "hybrid_error_model",
    "linear_plant",
    "lyapunov_P",
    "mrac_error_block",
    "reference_model",
]

# Companion-form input and output vectors shared by eqs. 24-25.
_b = np.array([[0.0], [1.0]])
_c = np.array([[1.0, 0.0]])


def _companion(a1, a0):
    """A of 1 / (s^2 + a1 s + a0) with state (y, y_dot): (2, 2)."""
    return np.array([[0.0, 1.0], [-a0, -a1]])


A_m = _companion(8.0, 25.0)  # reference model, eq. 24
A_p = _companion(3.0, 25.0)  # linear plant, eq. 25
for _X in (_b, _c, A_m, A_p):
    _X.setflags(write=False)  # shared module constants


def reference_model() -> control.StateSpace:
    """W_m = 1/(s^2 + 8 s + 25) (eq. 24): A_m (2, 2), b (2, 1), c (1, 2), state (y_m, yd_m)."""
    return control.ss(A_m, _b, _c, 0.0, name="W_m", inputs="r", outputs="y_m",
                      states=["y_m", "yd_m"])


def linear_plant() -> control.StateSpace:
    """G_p = 1/(s^2 + 3 s + 25) (eq. 25): A_p (2, 2), b (2, 1), c (1, 2), state (y, yd)."""
    return control.ss(A_p, _b, _c, 0.0, name="G_p", inputs="u", outputs="y", states=["y", "yd"])


def mrac_error_block(Q=None) -> control.StateSpace:
    """The v -> eps block b^T P (sI - A_m)^-1 b of the state-feedback MRAC: SISO, 2 states.

    State e = x - x_m (2,), input v = theta_tilde^T phi, output eps = b^T P e,
    P = lyapunov_P(A_m, Q).
    It is SPR by construction: A_m is Hurwitz, A_m^T P + P A_m = -Q < 0 and P b = (b^T P)^T, which
    are the KYP-lemma equations with L L^T = Q (and D = 0). With Q = I:
    eps / v = (0.065 s + 0.02) / (s^2 + 8 s + 25).
    """
    P = lyapunov_P(A_m, Q)
    return control.ss(A_m, _b, _b.T @ P, 0.0, name="mrac_error", inputs="v", outputs="eps",
                      states=["e", "ed"])


# ---------------------------------------------------------------------------------------------
# PID of paper VII.B


# One PID block of eq. 27 (Simulink's parallel form, filtered derivative); the gains of Table II
# live with the controller (rrarm.control.pid), which is what the simulations run.
PIDGains = PIDBlock


@dataclass(frozen=True)
class JointPID:
    """The two PID blocks of one joint: on the position error and on the velocity error."""

    position: PIDGains  # on q_i - q_di
    velocity: PIDGains  # on qd_i - qd_di


# Table II per joint; TABLE_II[0] is joint 1, TABLE_II[1] joint 2.
TABLE_II = (
    JointPID(position=_PID_TABLE["q1"], velocity=_PID_TABLE["qd1"]),
    JointPID(position=_PID_TABLE["q2"], velocity=_PID_TABLE["qd2"]),
)


def hybrid_error_model(pid: JointPID = TABLE_II[0], Q=None) -> control.StateSpace:
    """Error model of the hybrid PID + MRAC loop of paper VII.B on the linear plant: v -> eps.

    Loop (one joint, Fig. 8 on eqs. 24-25): the MRAC of `mrac_error_block`, unchanged, plus the
    PID of eq. 27 on the errors e = x - x_m = (e1, e2) = (y - y_m, yd - yd_m):

        u = k_x^T x + k_r r + u_pid,   u_pid = C_q(s)[e1] + C_qd(s)[e2]
        e_dot = A_m e + b (v + u_pid),  v = theta_tilde^T phi
        eps = b^T P e,  A_m^T P + P A_m = -Q,  k_dot = -gamma phi eps     (adaptive law unchanged)

    Hyperstability of the adaptive loop asks the linear block v -> eps to be (S)PR. Since
    (sI - A_m)^-1 b = (1, s)^T W_m(s), e2 = s e1 and

        G_h(s) = eps / v = b^T P (sI - A_m)^-1 b / (1 - K(s) W_m(s)),   K(s) = C_q(s) + s C_qd(s).

    State-space form, state xi = (e1, e2, z, f) (4,), with z = integral of e1 and f the derivative
    filter of C_q (f_dot = -N f + e1, so Kd N s/(s + N) e1 = Kd N e1 - Kd N^2 f):

        e1_dot = e2
        e2_dot = (-25 + Kp_q + Kd_q N_q + Ki_qd) e1 + (-8 + Kp_qd) e2 + Ki_q z - Kd_q N_q^2 f + v
        z_dot  = e1
        f_dot  = -N_q f + e1
        eps    = P[1, 0] e1 + P[1, 1] e2

    (a velocity-PID derivative, Kd_qd != 0, adds the analogous filter state g on e2; a zero Ki_q
    or Kd_q drops z or f). For Table II: A : (4, 4), B : (4, 1), C : (1, 4), D = 0.

    Assumptions. (1) The plant is G_p per joint (no arm nonlinearity, no coupling): the question
    is the linear block of the paper's own example. (2) The adaptive law is the MRAC law as is: the
    PID is added beside it (Fig. 8), nobody redesigns P. (3) The velocity PID's integrator holds
    Ki_qd * integral of e2 = Ki_qd (e1 - e1(0)) + its initial state; both are taken to start at 0,
    so it is a position gain Ki_qd on e1. (Kept as a separate state it would be a mode at s = 0
    that v cannot reach: an uncontrollable pole on the imaginary axis, not part of v -> eps.)

    What comes out (Table II, Q = I; the tests pin these numbers):
    - The closed loop is stable for both joints (poles about -969, -7.2 +- 18j, -0.209 for joint 1;
      -917, -6.7 +- 10.3j, -0.451 for joint 2).
    - G_h(0) = 0 exactly: the position integrator makes e -> 0 for a constant v (the equilibrium
      is e = 0, z = -v / Ki_q). So Z(j0) + Z(j0)^H = 0 and G_h is NOT strictly positive real, for
      any Q and any gains with Ki_q != 0: the integral action removes the strictness that the
      MRAC error block has.
    - Joint 1: G_h is positive real (2 Re G_h(jw) >= 0, touching 0 only at w = 0).
    - Joint 2: G_h is not even positive real: 2 Re G_h(jw) < 0 for 0 < w < ~1.21 rad/s, smallest
      about -5.5e-5 at w ~ 0.61 rad/s (near 0, G_h(s) ~ c1 s + c2 s^2 with c2 > 0).
    - PR-ness (not SPR-ness) depends on Q: with Q = diag(10, 1) both joints are PR, with
      Q = diag(1, 10) neither is. Without the position integral (Ki_q = 0, the rest of Table II
      kept) the block is SPR for both joints with Q = I.
    So for this formulation the paper's hyperstability claim does not follow from Table II: with
    Q = I joint 1 gets PR (hyperstability without the strictness that makes eps converge), joint 2
    gets neither.
    A law that correlates phi with b_h^T P_h xi, P_h from the closed-loop A (PID states included),
    would be SPR by construction, but that is a different adaptive law from the paper's.
    """
    P = lyapunov_P(A_m, Q)
    q, qd = pid.position, pid.velocity
    # States: e1, e2, then z and the derivative-filter states that the gains need (a zero gain
    # would leave a mode at s = 0 or -N that v cannot reach or eps cannot see).
    names = ["e1", "e2"]
    rows_e2 = {"e1": -25.0 + q.Kp + qd.Ki, "e2": -8.0 + qd.Kp}
    if q.Ki:
        names.append("z")
        rows_e2["z"] = q.Ki
    filters = []  # (state name, driving error, N)
    if q.Kd:
        rows_e2["e1"] += q.Kd * q.N
        rows_e2["f"] = -q.Kd * q.N**2
        filters.append(("f", "e1", q.N))
    if qd.Kd:
        rows_e2["e2"] += qd.Kd * qd.N
        rows_e2["g"] = -qd.Kd * qd.N**2
        filters.append(("g", "e2", qd.N))
    names += [name for name, _, _ in filters]
    idx = {name: i for i, name in enumerate(names)}
    n = len(names)
    A = np.zeros((n, n))
    A[idx["e1"], idx["e2"]] = 1.0
    for name, value in rows_e2.items():
        A[idx["e2"], idx[name]] = value
    if q.Ki:
        A[idx["z"], idx["e1"]] = 1.0
    for name, err, N in filters:
        A[idx[name], idx[name]] = -N
        A[idx[name], idx[err]] = 1.0
    B = np.zeros((n, 1))
    B[idx["e2"], 0] = 1.0
    C = np.zeros((1, n))
    C[0, :2] = (_b.T @ P)[0]
    return control.ss(A, B, C, 0.0, name="hybrid_error", inputs="v", outputs="eps", states=names)
