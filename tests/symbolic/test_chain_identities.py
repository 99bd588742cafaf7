"""Identities of the derived dynamics, for 2 and 3 links (docs/design.md §2):

    Y theta == H qrdd + C qrd + G            (+ D qrd with the friction parameters)
    H == H^T,   Hdot - 2C skew-symmetric    (C from Christoffel symbols of the first kind)
    d/dt dL/dqd - dL/dq == H qdd + C qd + G (Lagrange, from an independent kinetic energy)
    Y theta == Y_b theta_b,  Y_b of full column rank

Each subtle claim has a broken variant beside it that the same check must reject.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp


def theta_subs(reg):
    return dict(zip(reg.theta, reg.theta_expr))


def hdot(dyn, sym):
    c = dyn.chain
    return sym.time_derivative(dyn.H, c.q, c.qd)


def is_skew(N, angles, sym) -> bool:
    return sym.is_identically_zero(N + N.T, angles)


# -- the normal form the other tests rely on ----------------------------------------------------
def test_trig_normal_form_decides_zero(sym):
    q1, q2 = sp.symbols("q1 q2", real=True)
    a = sp.Symbol("a")
    assert sym.trig_normal_form(sp.sin(q1) ** 2 + sp.cos(q1) ** 2 - 1, [q1, q2]) == 0
    assert sym.trig_normal_form(a * sp.cos(q1 + q2) - a * (sp.cos(q1) * sp.cos(q2) - sp.sin(q1) * sp.sin(q2)), [q1, q2]) == 0
    assert sym.trig_normal_form(sp.sin(q1) ** 4 - (1 - sp.cos(q1) ** 2) ** 2, [q1]) == 0
    # ... and does not call non-identities zero.
    assert sym.trig_normal_form(sp.cos(q1 + q2) - sp.cos(q1) * sp.cos(q2), [q1, q2]) != 0
    assert sym.trig_normal_form(sp.sin(q1) ** 2 - sp.cos(q1) ** 2, [q1]) != 0


# -- regressor -----------------------------------------------------------------------------------
def test_regressor_identity(chain_n):
    """simplify(Y theta - (H qrdd + C qrd + G)) == 0 with theta = theta_expr."""
    dyn, reg = chain_n.dynamics, chain_n.regressor
    lhs = (reg.Y * reg.theta).subs(theta_subs(reg))
    rhs = dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G
    residual = sp.simplify(lhs - rhs)
    assert residual == sp.zeros(chain_n.chain.n, 1), f"Y theta - (H qrdd + C qrd + G) = {residual.T}"


def test_regressor_identity_with_friction(chain_n):
    dyn, reg = chain_n.dynamics, chain_n.regressor_friction
    assert reg.friction and len(reg.theta_expr) == len(chain_n.regressor.theta_expr) + chain_n.chain.n
    lhs = (reg.Y * reg.theta).subs(theta_subs(reg))
    rhs = dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G + dyn.D * reg.qrd
    residual = sp.simplify(lhs - rhs)
    assert residual == sp.zeros(chain_n.chain.n, 1), f"Y_f theta_f - (H qrdd + C qrd + G + D qrd) = {residual.T}"


def test_regressor_identity_rejects_broken_variants(chain_n, sym):
    """The identity fails when friction is left out of theta, or two theta entries swap
    (decided by the exact normal form: simplify() is slow on expressions that do not vanish)."""
    angles = list(chain_n.chain.q)
    dyn, reg = chain_n.dynamics, chain_n.regressor
    with_friction = dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G + dyn.D * reg.qrd
    lhs = (reg.Y * reg.theta).subs(theta_subs(reg))
    assert not sym.is_identically_zero(lhs - with_friction, angles), "friction-free Y matched D qrd"

    # theta1 = m1 lc1^2 and theta2 = m2 L1^2 share a column of Y (swapping them is invisible);
    # theta3 = m2 lc2^2 and theta4 = m2 L1 lc2 do not.
    swapped = list(reg.theta_expr)
    swapped[2], swapped[3] = swapped[3], swapped[2]
    lhs_swapped = (reg.Y * reg.theta).subs(dict(zip(reg.theta, swapped)))
    rhs = dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G
    assert not sym.is_identically_zero(lhs_swapped - rhs, angles), "theta3 <-> theta4 went unnoticed"
    assert sym.is_identically_zero(lhs - rhs, angles)   # the unbroken one passes the same check


def test_regressor_depends_on_state_only(chain_n):
    """Y is a function of (q, qd, qrd, qrdd) alone: no physical parameter leaks into it."""
    reg, c = chain_n.regressor_friction, chain_n.chain
    allowed = set(c.q) | set(c.qd) | set(reg.qrd) | set(reg.qrdd)
    leaked = reg.Y.free_symbols - allowed
    assert not leaked, f"Y contains parameters {sorted(map(str, leaked))}"


# -- structure of H and C ---------------------------------------------------------------------
def test_H_symmetric(chain_n):
    H = chain_n.dynamics.H
    assert sp.simplify(H - H.T) == sp.zeros(*H.shape)


def test_Hdot_minus_2C_skew_symmetric(chain_n, sym):
    dyn = chain_n.dynamics
    N = hdot(dyn, sym) - 2 * dyn.C
    residual = sp.simplify(N + N.T)
    assert residual == sp.zeros(*N.shape), f"(Hdot - 2C) + (Hdot - 2C)^T = {residual}"


def _c_alternative(dyn):
    """A non-Christoffel factorization with the same C qd:
        C'_kj = sum_i dH_kj/dq_i qd_i - 1/2 sum_i dH_ij/dq_k qd_i
    (C' qd = Hdot qd - 1/2 d(qd^T H qd)/dq, the Coriolis vector) -- valid dynamics, not skew."""
    c = dyn.chain
    n, q, qd = c.n, c.q, c.qd
    return sp.Matrix(n, n, lambda k, j: sum(
        (sp.diff(dyn.H[k, j], q[i]) * qd[i] - sp.Rational(1, 2) * sp.diff(dyn.H[i, j], q[k]) * qd[i] for i in range(n)),
        sp.S.Zero))


def _c_sign_error(dyn):
    """Christoffel symbols with the minus sign lost:
        c_ijk = 1/2 (dH_kj/dq_i + dH_ki/dq_j + dH_ij/dq_k).
    (Swapping the last two terms of the correct formula, or transposing C, is no broken variant
    for this check: Hdot - 2C stays skew -- see test_skew_but_wrong_C_is_caught_by_C_qd.)"""
    c = dyn.chain
    n, q, qd = c.n, c.q, c.qd
    return sp.Matrix(n, n, lambda k, j: sum(
        (sp.Rational(1, 2) * (sp.diff(dyn.H[k, j], q[i]) + sp.diff(dyn.H[k, i], q[j]) + sp.diff(dyn.H[i, j], q[k])) * qd[i]
         for i in range(n)), sp.S.Zero))


def _c_missing_half(dyn):
    """The factor 1/2 of the Christoffel symbols forgotten: C' = 2 C."""
    return 2 * dyn.C


@pytest.mark.parametrize("variant", [_c_alternative, _c_sign_error, _c_missing_half],
                         ids=["C_qd_preserving", "christoffel_sign_error", "missing_half"])
def test_skew_check_rejects_non_christoffel_C(chain_n, sym, variant):
    dyn = chain_n.dynamics
    C_bad = variant(dyn)
    assert not sym.is_identically_zero(C_bad - dyn.C, list(chain_n.chain.q)), "variant is not broken"
    N = hdot(dyn, sym) - 2 * C_bad
    assert not is_skew(N, list(chain_n.chain.q), sym), f"{variant.__name__}: Hdot - 2C' passed the skew check"


def test_C_qd_preserving_variant_has_same_dynamics(chain_n, sym):
    """The first broken variant above is subtle: it gives exactly the same C qd (so the same
    equations of motion); only skew-symmetry tells it apart from the Christoffel C."""
    dyn = chain_n.dynamics
    qd = chain_n.chain.qd
    assert sym.is_identically_zero(_c_alternative(dyn) * qd - dyn.C * qd, list(chain_n.chain.q))


def _c_swapped_christoffel_terms(dyn):
    """Christoffel symbols with the two last terms' roles swapped:
        c_ijk = 1/2 (dH_kj/dq_i + dH_ij/dq_k - dH_ki/dq_j)."""
    c = dyn.chain
    n, q, qd = c.n, c.q, c.qd
    return sp.Matrix(n, n, lambda k, j: sum(
        (sp.Rational(1, 2) * (sp.diff(dyn.H[k, j], q[i]) + sp.diff(dyn.H[i, j], q[k]) - sp.diff(dyn.H[k, i], q[j])) * qd[i]
         for i in range(n)), sp.S.Zero))


@pytest.mark.parametrize("variant", [lambda dyn: dyn.C.T, _c_swapped_christoffel_terms], ids=["C_transposed", "swapped_terms"])
def test_skew_but_wrong_C_is_caught_by_C_qd(chain_n, sym, variant):
    """Skew-symmetry alone does not pin C down: Hdot - 2C^T = -(Hdot - 2C)^T is skew, and so is
    Hdot - 2C' for Christoffel symbols with the last two terms swapped.  These are caught by
    C qd instead (which Lagrange's equations below pin down)."""
    dyn, c = chain_n.dynamics, chain_n.chain
    angles = list(c.q)
    C_bad = variant(dyn)
    assert is_skew(hdot(dyn, sym) - 2 * C_bad, angles, sym)
    assert not sym.is_identically_zero(C_bad * c.qd - dyn.C * c.qd, angles)


# -- Lagrange's equations from an independently built Lagrangian ---------------------------------
def _independent_lagrangian(chain):
    """T and V from centre-of-mass positions written here (not from derive's H):
    link i at absolute angle phi_i = q_1 + ... + q_i, centre of mass
    p_ci = sum_{a<i} L_a (cos phi_a, sin phi_a) + lc_i (cos phi_i, sin phi_i),
    T = sum 1/2 m_i |dp_ci/dt|^2 + 1/2 I_i phidot_i^2,  V = sum m_i g y_ci."""
    q, qd = chain.q, chain.qd
    T, V = sp.S.Zero, sp.S.Zero
    for i in range(chain.n):
        phi = [sum(q[: a + 1]) for a in range(i + 1)]
        phid = [sum(qd[: a + 1]) for a in range(i + 1)]
        x = sum(chain.L[a] * sp.cos(phi[a]) for a in range(i)) + chain.lc[i] * sp.cos(phi[i])
        y = sum(chain.L[a] * sp.sin(phi[a]) for a in range(i)) + chain.lc[i] * sp.sin(phi[i])
        vx = sum(sp.diff(x, q[j]) * qd[j] for j in range(chain.n))
        vy = sum(sp.diff(y, q[j]) * qd[j] for j in range(chain.n))
        T += sp.Rational(1, 2) * chain.m[i] * (vx**2 + vy**2) + sp.Rational(1, 2) * chain.I[i] * phid[i] ** 2
        V += chain.m[i] * chain.g * y
    return T, V


def _euler_lagrange(chain, Lag, qdd):
    q, qd = chain.q, chain.qd
    dL_dqd = sp.Matrix([sp.diff(Lag, v) for v in qd])
    ddt = sp.zeros(chain.n, 1)
    for i in range(chain.n):
        ddt += sp.diff(dL_dqd, q[i]) * qd[i] + sp.diff(dL_dqd, qd[i]) * qdd[i]
    return ddt - sp.Matrix([sp.diff(Lag, v) for v in q])


_LAGRANGE_CACHE: dict = {}


def _lagrange_torque(chain):
    """(qdd, T, V, d/dt dL/dqd - dL/dq), computed once per chain."""
    if chain.n not in _LAGRANGE_CACHE:
        qdd = chain.vector("qdd")
        T, V = _independent_lagrangian(chain)
        _LAGRANGE_CACHE[chain.n] = (qdd, T, V, _euler_lagrange(chain, T - V, qdd))
    return _LAGRANGE_CACHE[chain.n]


def test_lagrange_equations(chain_n, sym):
    c, dyn = chain_n.chain, chain_n.dynamics
    qdd, T, V, tau_lagrange = _lagrange_torque(c)
    tau_model = dyn.H * qdd + dyn.C * c.qd + dyn.G
    residual = sym.matrix_normal_form(tau_lagrange - tau_model, list(c.q))
    assert residual == sp.zeros(c.n, 1), f"d/dt dL/dqd - dL/dq - (H qdd + C qd + G) = {residual.T}"
    # The derived energies agree with the independent ones as well.
    assert sym.trig_normal_form(dyn.T - T, list(c.q)) == 0
    assert sym.trig_normal_form(dyn.V - V, list(c.q)) == 0


def test_lagrange_check_rejects_transposed_C(chain_n, sym):
    c, dyn = chain_n.chain, chain_n.dynamics
    qdd, _, _, tau_lagrange = _lagrange_torque(c)
    broken = dyn.H * qdd + dyn.C.T * c.qd + dyn.G
    assert not sym.is_identically_zero(tau_lagrange - broken, list(c.q))


# -- base parameters -----------------------------------------------------------------------------
def _stacked(matrix, symbols, rng, samples=30):
    f = sp.lambdify(symbols, matrix, "numpy")
    return np.vstack([np.asarray(f(*rng.uniform(-3, 3, len(symbols))), float) for _ in range(samples)])


def test_Y_b_full_column_rank_numerically(chain_n):
    """Y_b stacked over random states has full column rank, and loses nothing of Y's rank."""
    rng = np.random.default_rng(1234 + chain_n.chain.n)
    states = chain_n.state_symbols
    Wb = _stacked(chain_n.base.Y_b, states, rng)
    W = _stacked(chain_n.regressor.Y, states, np.random.default_rng(1234 + chain_n.chain.n))
    r = Wb.shape[1]
    assert np.linalg.matrix_rank(Wb) == r, f"Y_b ({Wb.shape[1]} columns) has rank {np.linalg.matrix_rank(Wb)}"
    assert np.linalg.matrix_rank(W) == r, "Y_b does not span the columns of Y"
    # The rank test does detect dependent columns: the full Y is rank deficient.
    assert W.shape[1] > r
    s = np.linalg.svd(Wb, compute_uv=False)
    assert s[-1] / s[0] > 1e-8, f"Y_b is numerically ill-conditioned: singular values {s}"


def test_Y_theta_equals_Y_b_theta_b(chain_n, sym):
    reg, base = chain_n.regressor, chain_n.base
    residual = sym.matrix_normal_form(reg.Y * reg.theta - base.Y_b * base.theta_b, list(chain_n.chain.q))
    assert residual == sp.zeros(chain_n.chain.n, 1), f"Y theta - Y_b theta_b = {residual.T}"


def test_Y_b_theta_b_gives_dynamics(chain_n, sym):
    """Y_b theta_b(p) == H qrdd + C qrd + G with the base parameters in physical terms."""
    dyn, reg, base = chain_n.dynamics, chain_n.regressor, chain_n.base
    theta_b = base.theta_b.subs(theta_subs(reg))
    residual = sym.matrix_normal_form(base.Y_b * theta_b - (dyn.H * reg.qrdd + dyn.C * reg.qrd + dyn.G), list(chain_n.chain.q))
    assert residual == sp.zeros(chain_n.chain.n, 1)


def test_Y_b_theta_b_rejects_dropped_dependency(chain_n, sym):
    """Broken variant: keeping only the independent thetas (dropping B theta_dep) is detected."""
    reg, base = chain_n.regressor, chain_n.base
    naive = sp.Matrix([reg.theta[i] for i in base.independent])
    assert naive != base.theta_b, "no dependent columns: nothing to test"
    assert not sym.is_identically_zero(reg.Y * reg.theta - base.Y_b * naive, list(chain_n.chain.q))
