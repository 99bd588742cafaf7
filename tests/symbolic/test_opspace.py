"""Operational-space dynamics (paper eq. 13, derive/opspace.py) and the Lyapunov derivations of
operational-space adaptive control (eqs. 14-15) and adaptive force control (eqs. 16-18).

Every expression of the RR arm here is a trigonometric polynomial over a power of
det J = L1 L2 sin q2, so an identity E == 0 is decided exactly by multiplying by that power and
taking the normal form of conftest.trig_normal_form.  Each claim has a broken variant that must fail.
"""
from __future__ import annotations

import random

import pytest
import sympy as sp

from derive.opspace import derive_opspace


@pytest.fixture(scope="module")
def op(rr):
    return derive_opspace(rr.dynamics, rr.regressor)


def vanishes(expr, det, power, angles, sym) -> bool:
    """expr * det^power is a trigonometric polynomial; is it identically zero?"""
    return sym.trig_normal_form(sp.expand(expr * det**power), angles) == 0


def matrix_vanishes(M, det, power, angles, sym) -> bool:
    return all(vanishes(e, det, power, angles, sym) for e in sp.Matrix(M))


def at_random_point(expr, seed=0):
    """expr at seeded random rationals for every free symbol (a nonzero value disproves an identity)."""
    rnd = random.Random(seed)
    values = {s: sp.Rational(rnd.randint(1, 97), rnd.randint(1, 13)) for s in sp.sympify(expr).free_symbols}
    return sp.N(sp.sympify(expr).xreplace(values), 30)


# -- eq. 13 ---------------------------------------------------------------------------------------
def test_det_J_is_L1_L2_sin_q2(rr, op, sym):
    L1, L2 = rr.chain.L
    assert op.det_J == L1 * L2 * sp.sin(rr.chain.q[1])
    assert sym.trig_normal_form(rr.dynamics.J.det() - op.det_J, list(rr.chain.q)) == 0


def test_J_inv_is_the_inverse(rr, op, sym):
    q = list(rr.chain.q)
    assert matrix_vanishes(op.J_inv * rr.dynamics.J - sp.eye(2), op.det_J, 1, q, sym)
    assert matrix_vanishes(rr.dynamics.J * op.J_inv - sp.eye(2), op.det_J, 1, q, sym)


def test_Mx_Vx_Gx_are_the_textbook_products(rr, op, sym):
    """M_x = J^-T H J^-1, V_x = J^-T (C - H J^-1 Jdot) J^-1, G_x = J^-T G, as unexpanded products
    (the derivation expands numerators; J^-1 is checked above)."""
    dyn, q = rr.dynamics, list(rr.chain.q)
    Ji = op.J_inv
    assert matrix_vanishes(op.Mx - Ji.T * dyn.H * Ji, op.det_J, 2, q, sym)
    assert matrix_vanishes(op.Vx - Ji.T * (dyn.C - dyn.H * Ji * dyn.Jdot) * Ji, op.det_J, 3, q, sym)
    assert matrix_vanishes(op.Gx - Ji.T * dyn.G, op.det_J, 1, q, sym)
    assert matrix_vanishes(op.Mx - op.Mx.T, op.det_J, 2, q, sym)


def test_task_space_dynamics_reproduce_the_joint_space_dynamics(rr, op, sym):
    """With xd = J qd and xdd = J qdd + Jdot qd:  J^T (M_x xdd + V_x xd + G_x) == H qdd + C qd + G."""
    dyn, c = rr.dynamics, rr.chain
    qdd = sp.Matrix(sp.symbols("qdd1:3", real=True))
    xd, xdd = dyn.J * c.qd, dyn.J * qdd + dyn.Jdot * c.qd
    residual = dyn.J.T * (op.Mx * xdd + op.Vx * xd + op.Gx) - (dyn.H * qdd + dyn.C * c.qd + dyn.G)
    assert matrix_vanishes(residual, op.det_J, 3, list(c.q), sym)


def test_Mx_dot_minus_2Vx_is_skew_symmetric(rr, op, sym):
    q, qd = rr.chain.q, rr.chain.qd
    S = sym.time_derivative(op.Mx, q, qd) - 2 * op.Vx
    assert matrix_vanishes(S + S.T, op.det_J, 3, list(q), sym)


def test_broken_Vx_without_the_Jdot_term_is_not_skew(rr, op, sym):
    """The naive V_x = J^-T C J^-1 (dropping - H J^-1 Jdot) breaks the skew-symmetry."""
    dyn, q, qd = rr.dynamics, rr.chain.q, rr.chain.qd
    Ji = op.J_inv
    S = sym.time_derivative(op.Mx, q, qd) - 2 * (Ji.T * dyn.C * Ji)
    assert not matrix_vanishes(S + S.T, op.det_J, 3, list(q), sym)


def test_s_Vx_s_is_not_zero(rr, op):
    """Paper eq. 15 keeps -s^T V_x s in Vdot.  That term is not zero by itself (V_x is not skew):
    what vanishes is s^T (Mdot_x - 2 V_x) s, so the correct Vdot has no V_x term."""
    s = sp.Matrix(sp.symbols("s1:3", real=True))
    assert abs(at_random_point((s.T * op.Vx * s)[0])) > 1e-6


# -- the task-space regressor ----------------------------------------------------------------------
def test_Yx_regressor_identity(rr, op, sym):
    """Y_x theta(p) == M_x xrdd + V_x xrd + G_x, theta = eq. 22 of the physical parameters."""
    theta = sp.Matrix(rr.regressor.theta_expr)
    residual = op.Yx * theta - (op.Mx * op.xrdd + op.Vx * op.xrd + op.Gx)
    assert matrix_vanishes(residual, op.det_J, 3, list(rr.chain.q), sym)


def test_Yx_identity_fails_with_another_theta(rr, op):
    """A permuted theta (m2 L1 lc2 <-> m2 lc2^2) does not satisfy the identity."""
    theta = list(rr.regressor.theta_expr)
    theta[2], theta[3] = theta[3], theta[2]
    residual = op.Yx * sp.Matrix(theta) - (op.Mx * op.xrdd + op.Vx * op.xrd + op.Gx)
    assert abs(at_random_point(residual[0], seed=3)) > 1e-6


def test_Yx_is_the_joint_regressor_at_the_mapped_references(rr, op, sym):
    """Y_x = J^-T Y(q, qd, J^-1 xrd, J^-1 (xrdd - Jdot J^-1 xrd))."""
    dyn, reg = rr.dynamics, rr.regressor
    Ji = op.J_inv
    qrd = Ji * op.xrd
    qrdd = Ji * (op.xrdd - dyn.Jdot * qrd)
    mapped = Ji.T * reg.Y.subs({**dict(zip(reg.qrd, qrd)), **dict(zip(reg.qrdd, qrdd))}, simultaneous=True)
    assert matrix_vanishes(op.Yx - mapped, op.det_J, 3, list(rr.chain.q), sym)


def test_theta_is_eq22_and_lengths_are_kinematic_parameters(rr, op):
    """theta stays eq. 22; Y_x depends on the state and on the lengths L1, L2 only (no mass,
    centre of mass, inertia or g), which is why rrarm_rr_Yx takes p."""
    c = rr.chain
    assert op.theta == rr.regressor.theta and op.Yx.shape == (2, 9)
    state = {*c.q, *c.qd, *op.xrd, *op.xrdd}
    free = op.Yx.free_symbols
    assert free - state == set(c.L)
    assert set(op.kinematic) == set(c.L)


# -- Lyapunov: operational-space adaptive control (eqs. 12-15) ----------------------------------------
def test_sliding_variable_derivative_is_xdd_minus_xrdd(rr):
    """With x_e = fk(q) - x_d, s = xd_e + lambda x_e, xrdd = xdd_d - lambda xd_e:  sdot == xdd - xrdd
    along any motion q(t) and any desired x_d(t)."""
    t, lam = sp.Symbol("t"), sp.Symbol("lambda", positive=True)
    dyn, c = rr.dynamics, rr.chain
    qt = {c.q[i]: sp.Function(f"q{i + 1}")(t) for i in range(2)}
    x_d = sp.Matrix([sp.Function(f"x_d{i + 1}")(t) for i in range(2)])
    x = dyn.fk.xreplace(qt)
    xd = x.diff(t)
    s = (xd - x_d.diff(t)) + lam * (x - x_d)
    xrdd = x_d.diff(t, 2) - lam * (xd - x_d.diff(t))
    assert sp.simplify(s.diff(t) - (xd.diff(t) - xrdd)) == sp.zeros(2, 1)


def _opspace_Vdot(rr, op, adaptive_sign=-1, environment=False):
    """Vdot + s^T K_D s along the closed loop (should be 0), V = 1/2 (s^T M_x s + theta_tilde^T
    Gamma^-1 theta_tilde), by the chain rule in (s, q, theta_hat) with:

      sdot = xdd - xrdd                                        (the definitions of s, xrd, xrdd)
      plant  M_x xdd + V_x xd + G_x = F + F_env,  xd = s + xrd (eq. 13; F_env: the wall)
      law    F = Y_x theta_hat - K_D s - F_env_hat              (eq. 6 in task space, eq. 12)
      adapt  theta_hat_dot = adaptive_sign Gamma Y_x^T s         (eq. 7: adaptive_sign = -1)

    The plant is substituted through the coefficient of xdd in Vdot, which is checked to be M_x s.
    s, xrd, xrdd, q, qd are independent symbols: the identity holds for all of them, in
    particular for s = J qd - xrd."""
    c = rr.chain
    s = sp.Matrix(sp.symbols("s1:3", real=True))
    xdd = sp.Matrix(sp.symbols("xdd1:3", real=True))
    theta_hat = sp.Matrix(sp.symbols("theta_hat1:10", real=True))
    gamma = sp.symbols("gamma1:10", positive=True)
    k11, k12, k22 = sp.symbols("k11 k12 k22", real=True)
    K_D = sp.Matrix([[k11, k12], [k12, k22]])
    theta = sp.Matrix(rr.regressor.theta_expr)
    theta_tilde = theta_hat - theta

    V = sp.Rational(1, 2) * (s.T * op.Mx * s)[0] + sp.Rational(1, 2) * sum(theta_tilde[k] ** 2 / gamma[k] for k in range(9))
    F_env = sp.Matrix([-sp.Symbol("k_e", positive=True) * sp.Symbol("delta_x"), 0]) if environment else sp.zeros(2, 1)
    F = op.Yx * theta_hat - K_D * s - F_env
    theta_hat_dot = adaptive_sign * sp.diag(*gamma) * op.Yx.T * s
    sdot = xdd - op.xrdd
    grad = sp.Matrix([V])
    Vdot = ((grad.jacobian(s) * sdot)[0] + (grad.jacobian(c.q) * c.qd)[0]
            + (grad.jacobian(theta_hat) * theta_hat_dot)[0])
    coefficient = sp.Matrix([Vdot]).jacobian(xdd).T
    assert (coefficient - op.Mx * s).applyfunc(sp.expand) == sp.zeros(2, 1)
    xd = s + op.xrd
    Vdot_closed = Vdot.xreplace(dict(zip(xdd, [0, 0]))) + (s.T * (F + F_env - op.Vx * xd - op.Gx))[0]
    return Vdot_closed + (s.T * K_D * s)[0]


def test_opspace_Vdot_is_minus_s_KD_s(rr, op, sym):
    """Vdot = -s_x^T K_D s_x exactly (K_D any symmetric matrix, Gamma any positive diagonal)."""
    assert vanishes(_opspace_Vdot(rr, op), op.det_J, 3, list(rr.chain.q), sym)


def test_opspace_Vdot_with_the_adaptive_law_sign_flipped_is_not(rr, op):
    """theta_hat_dot = +Gamma Y_x^T s leaves -2 theta_tilde^T Y_x^T s in Vdot."""
    assert abs(at_random_point(_opspace_Vdot(rr, op, adaptive_sign=+1))) > 1e-6


def test_force_on_wall_Vdot_is_minus_s_KD_s(rr, op, sym):
    """The arm on the wall: the known environment force is compensated, Vdot = -s^T K_D s (eq. 18
    with m -> M_x)."""
    assert vanishes(_opspace_Vdot(rr, op, environment=True), op.det_J, 3, list(rr.chain.q), sym)


# -- Lyapunov: adaptive force control of eq. 16 --------------------------------------------------------
def _force_Vdot(adaptive_sign=-1, known_spring=True):
    """Vdot + K_D s^2 for m xdd + k_e x = f (eq. 16), V = 1/2 (m s^2 + m_tilde^2 / gamma) (eq. 17),
    x_d = f_d / k_e, s = xd_e + lambda x_e, xrdd = xdd_d - lambda xd_e, with the law
    f = m_hat xrdd + k_e x - K_D s and m_hat_dot = adaptive_sign gamma xrdd s.  Time derivatives
    through the chain rule in (x, xd, f_d, fd_d, m_hat)."""
    m, k_e, K_D, lam, gamma = sp.symbols("m k_e K_D lambda gamma", positive=True)
    x, xd, f_d, fd_d, fdd_d, m_hat = sp.symbols("x xd f_d fd_d fdd_d m_hat", real=True)
    x_d, xd_d, xdd_d = f_d / k_e, fd_d / k_e, fdd_d / k_e
    s = (xd - xd_d) + lam * (x - x_d)
    xrdd = xdd_d - lam * (xd - xd_d)
    f = m_hat * xrdd + (k_e * x if known_spring else 0) - K_D * s
    xdd = (f - k_e * x) / m                                    # the plant, eq. 16
    m_hat_dot = adaptive_sign * gamma * xrdd * s
    V = sp.Rational(1, 2) * (s * m * s + (m_hat - m) ** 2 / gamma)
    rates = {x: xd, xd: xdd, f_d: fd_d, fd_d: fdd_d, m_hat: m_hat_dot}
    Vdot = sum(sp.diff(V, var) * rate for var, rate in rates.items())
    return sp.simplify(Vdot + K_D * s**2)


def test_force_Vdot_is_minus_s_KD_s():
    """eq. 18: Vdot = -s K_D s <= 0."""
    assert _force_Vdot() == 0


@pytest.mark.parametrize("broken", [dict(adaptive_sign=+1), dict(known_spring=False)],
                         ids=["adaptive-law-sign-flipped", "spring-not-compensated"])
def test_broken_force_laws_do_not_give_eq18(broken):
    assert _force_Vdot(**broken) != 0
