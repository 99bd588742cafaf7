"""The RR arm against the paper (section VI.A, eqs. 19, 20, 22; docs/design.md §2) and against an
independent textbook closed form (Spong, Hutchinson & Vidyasagar, "Robot Modeling and
Control", §7.4.2 "planar elbow manipulator")."""
from __future__ import annotations

import pytest
import sympy as sp


@pytest.fixture(scope="module")
def s(rr):
    """Short names for the RR symbols."""
    c = rr.chain
    (q1, q2), (qd1, qd2) = list(c.q), list(c.qd)
    (m1, m2), (L1, L2), (lc1, lc2), (I1, I2), (d1, d2) = c.m, c.L, c.lc, c.I, c.d
    qdd1, qdd2 = sp.symbols("qdd1 qdd2", real=True)
    return dict(q1=q1, q2=q2, qd1=qd1, qd2=qd2, qdd1=qdd1, qdd2=qdd2, m1=m1, m2=m2, L1=L1, L2=L2,
                lc1=lc1, lc2=lc2, I1=I1, I2=I2, g=c.g, d1=d1, d2=d2)


def zero(M) -> bool:
    M = sp.Matrix(M)
    return sp.simplify(M) == sp.zeros(*M.shape)


# -- eq. 22 ----------------------------------------------------------------------------------------
def test_theta_is_eq22_in_order(rr, s):
    m1, m2, L1, lc1, lc2, I1, I2, g = (s[k] for k in ("m1", "m2", "L1", "lc1", "lc2", "I1", "I2", "g"))
    eq22 = [m1 * lc1**2, m2 * L1**2, m2 * lc2**2, m2 * L1 * lc2, I1, I2, m1 * lc1 * g, m2 * L1 * g, m2 * lc2 * g]
    got = list(rr.regressor.theta_expr)
    assert len(got) == 9
    for k, (a, b) in enumerate(zip(got, eq22)):
        assert sp.expand(a - b) == 0, f"theta{k + 1} = {a}, eq. 22 has {b} (theta = {got})"


def test_theta_friction_appends_d(rr, s):
    got = list(rr.regressor_friction.theta_expr)
    assert got[:9] == list(rr.regressor.theta_expr)
    assert got[9:] == [s["d1"], s["d2"]]


def test_Y_shapes(rr):
    assert rr.regressor.Y.shape == (2, 9)
    assert rr.regressor_friction.Y.shape == (2, 11)
    assert rr.base.Y_b.shape == (2, 5)


# -- eqs. 19-20 ------------------------------------------------------------------------------------
def paper_eqs_19_20(s, velocity_sign=-1):
    """tau = H qdd + C qd as printed in the paper (its special case lc = L, I = 0, g = 0):
    eq. 19: tau1 = [(m1+m2) L1^2 + m2 L2^2 + 2 m2 L1 L2 c2] qdd1 + [m2 L2^2 + m2 L1 L2 c2] qdd2
                   - 2 m2 L1 L2 s2 qd1 qd2 - m2 L1 L2 s2 qd2^2
    eq. 20: tau2 = [m2 L2^2 + m2 L1 L2 c2] qdd1 + m2 L2^2 qdd2 + m2 L1 L2 s2 qd1^2
    velocity_sign=+1 is a deliberately broken copy (the sign of eq. 19's velocity terms)."""
    m1, m2, L1, L2 = s["m1"], s["m2"], s["L1"], s["L2"]
    c2, s2 = sp.cos(s["q2"]), sp.sin(s["q2"])
    qd1, qd2, qdd1, qdd2 = s["qd1"], s["qd2"], s["qdd1"], s["qdd2"]
    tau1 = ((m1 + m2) * L1**2 + m2 * L2**2 + 2 * m2 * L1 * L2 * c2) * qdd1 + (m2 * L2**2 + m2 * L1 * L2 * c2) * qdd2 \
        + velocity_sign * (2 * m2 * L1 * L2 * s2 * qd1 * qd2 + m2 * L1 * L2 * s2 * qd2**2)
    tau2 = (m2 * L2**2 + m2 * L1 * L2 * c2) * qdd1 + m2 * L2**2 * qdd2 + m2 * L1 * L2 * s2 * qd1**2
    return sp.Matrix([tau1, tau2])


def special_case(rr, s):
    """lc_i = L_i, I_i = 0, g = 0."""
    return {s["lc1"]: s["L1"], s["lc2"]: s["L2"], s["I1"]: 0, s["I2"]: 0, s["g"]: 0}


def derived_tau(rr, s):
    dyn = rr.dynamics
    qdd = sp.Matrix([s["qdd1"], s["qdd2"]])
    return (dyn.H * qdd + dyn.C * rr.chain.qd + dyn.G).subs(special_case(rr, s))


def test_paper_eqs_19_20_recovered(rr, s):
    residual = sp.simplify(derived_tau(rr, s) - paper_eqs_19_20(s))
    assert residual == sp.zeros(2, 1), f"derived - eqs. 19-20 = {residual.T}"


def test_paper_eqs_19_20_inertia_matrix_and_velocity_terms(rr, s):
    """The same comparison split into H (the qdd coefficients) and C qd (the rest)."""
    sub = special_case(rr, s)
    paper = paper_eqs_19_20(s)
    qdd = [s["qdd1"], s["qdd2"]]
    H_paper = paper.jacobian(qdd)
    Cqd_paper = paper.subs({qdd[0]: 0, qdd[1]: 0})
    assert zero(rr.dynamics.H.subs(sub) - H_paper), f"H = {rr.dynamics.H.subs(sub)}, eqs. 19-20: {H_paper}"
    assert zero((rr.dynamics.C * rr.chain.qd).subs(sub) - Cqd_paper)
    assert rr.dynamics.G.subs(sub) == sp.zeros(2, 1)


def test_paper_comparison_rejects_sign_slip(rr, s, sym):
    """Broken variant: eq. 19 with the opposite sign of the velocity terms is not recovered.
    (Non-identities are decided by the exact normal form: simplify() is slow on them.)"""
    assert not sym.is_identically_zero(derived_tau(rr, s) - paper_eqs_19_20(s, velocity_sign=+1), [s["q1"], s["q2"]])


def test_paper_comparison_needs_the_special_case(rr, s, sym):
    """Without lc = L, I = 0, g = 0 the general model differs from eqs. 19-20."""
    dyn = rr.dynamics
    qdd = sp.Matrix([s["qdd1"], s["qdd2"]])
    assert not sym.is_identically_zero(dyn.H * qdd + dyn.C * rr.chain.qd + dyn.G - paper_eqs_19_20(s), [s["q1"], s["q2"]])


# -- base parameters (docs/design.md §2) --------------------------------------------------------------
def test_base_parameters_are_the_design_combinations(rr):
    t = rr.regressor.theta     # theta1..theta9 (0-based below)
    expected = [t[0] + t[1] + t[4], t[2] + t[5], t[3], t[6] + t[7], t[8]]
    got = list(rr.base.theta_b)
    assert len(got) == 5, f"{len(got)} base parameters: {got}"
    for k, (a, b) in enumerate(zip(got, expected)):
        assert sp.expand(a - b) == 0, f"theta_b[{k}] = {a}, docs/design.md §2 has {b} (theta_b = {got})"


# -- independent textbook closed form (Spong et al., planar elbow manipulator) --------------------
def spong_rr(s):
    """H, C, G, fk, J of the two-link planar arm written out by hand:
        H11 = m1 lc1^2 + m2 (L1^2 + lc2^2 + 2 L1 lc2 c2) + I1 + I2
        H12 = H21 = m2 (lc2^2 + L1 lc2 c2) + I2,      H22 = m2 lc2^2 + I2
        h = -m2 L1 lc2 s2,  C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]
        G1 = (m1 lc1 + m2 L1) g c1 + m2 lc2 g c12,    G2 = m2 lc2 g c12
        x = L1 c1 + L2 c12,  y = L1 s1 + L2 s12."""
    m1, m2, L1, L2, lc1, lc2, I1, I2, g = (s[k] for k in ("m1", "m2", "L1", "L2", "lc1", "lc2", "I1", "I2", "g"))
    q1, q2, qd1, qd2 = s["q1"], s["q2"], s["qd1"], s["qd2"]
    c1, c2, s1, s2 = sp.cos(q1), sp.cos(q2), sp.sin(q1), sp.sin(q2)
    c12, s12 = sp.cos(q1 + q2), sp.sin(q1 + q2)
    H = sp.Matrix([[m1 * lc1**2 + m2 * (L1**2 + lc2**2 + 2 * L1 * lc2 * c2) + I1 + I2, m2 * (lc2**2 + L1 * lc2 * c2) + I2],
                   [m2 * (lc2**2 + L1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
    h = -m2 * L1 * lc2 * s2
    C = sp.Matrix([[h * qd2, h * (qd1 + qd2)], [-h * qd1, 0]])
    G = sp.Matrix([(m1 * lc1 + m2 * L1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12])
    fk = sp.Matrix([L1 * c1 + L2 * c12, L1 * s1 + L2 * s12])
    J = sp.Matrix([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    Jdot = sp.Matrix([[-L1 * c1 * qd1 - L2 * c12 * (qd1 + qd2), -L2 * c12 * (qd1 + qd2)],
                      [-L1 * s1 * qd1 - L2 * s12 * (qd1 + qd2), -L2 * s12 * (qd1 + qd2)]])
    return dict(H=H, C=C, G=G, fk=fk, J=J, Jdot=Jdot, D=sp.diag(s["d1"], s["d2"]))


@pytest.mark.parametrize("name", ["H", "C", "G", "D", "fk", "J", "Jdot"])
def test_textbook_closed_form(rr, s, name):
    derived = getattr(rr.dynamics, name)
    book = spong_rr(s)[name]
    residual = sp.simplify(derived - book)
    assert residual == sp.zeros(*book.shape), f"{name}: derived - textbook = {residual}"


def test_textbook_comparison_rejects_transposed_C(rr, s, sym):
    """Broken variant: the textbook C transposed (a common slip) differs from the derived C."""
    assert not sym.is_identically_zero(rr.dynamics.C - spong_rr(s)["C"].T, [s["q1"], s["q2"]])
