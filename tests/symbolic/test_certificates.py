"""Stability certificates (derive/certificates/): the Lyapunov identities of every controller, and
the variants the checker must refuse, each with the offending term.

    adaptive:  V = 1/2 (s^T H s + theta_tilde^T Gamma^-1 theta_tilde),  Vdot = -s^T (K_D + D) s
    PD:        V = 1/2 qd^T H qd + 1/2 e^T K_P e (+ U),                 Vdot = -qd^T (K_D + D) qd
    opspace:   V = 1/2 (s_x^T M_x s_x + ...),                           Vdot = -s_x^T K_D s_x
    force:     V = 1/2 (m s^2 + theta_tilde^2 / gamma),                 Vdot = -K_D s^2
    computed torque: V = 1/2 edot^T edot + 1/2 e^T K_P e,               Vdot = -edot^T K_D edot
    linear MRAC: V = e^T P e + (b/gamma) theta_tilde^T theta_tilde,     Vdot = -e^T Q e

Every identity is decided exactly (trigonometric normal form of polynomials), on the abstract
model (free symbols + the lemmas proved on the derived matrices) and again end to end on the
explicit derived H, C, G, D; the two must agree, residual for residual.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import sympy as sp

from derive.certificates import CertificateError, Term, all_certificates, check_lyapunov, rr_derivation
from derive.certificates.algebra import PolyContext, TrigRing, express
from derive.certificates.build import ENTRIES
from derive.certificates.catalog import adaptive, pd, quad
from derive.certificates.core import decide
from derive.certificates.emit import FILENAME, certificates_document, dumps
from derive.certificates.models import abstract_model, coriolis_without_skew, explicit_model
from derive.certificates.task_space import task_space

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def der():
    return rr_derivation()


@pytest.fixture(scope="module")
def certs(der):
    """Every certificate, explicit cross-check included (~4 s)."""
    return {c.name: c for c in all_certificates(der)}


def conditions(cert):
    return {(r[k], r["requirement"]) for r in (c.record() for c in cert.conditions)
            for k in ("matrix", "gain", "model", "trajectory") if k in r}


# -- the certificates the project relies on ------------------------------------------------------------
@pytest.mark.parametrize("name, Vdot", [
    ("pd_gravity_compensated", "-qd^T (K_D + D) qd"),
    ("pd_uncompensated", "-qd^T (K_D + D) qd"),
    ("adaptive_joint_space", "-s^T (K_D + D) s"),
    ("adaptive_operational_space", "-s_x^T K_D s_x"),
    ("adaptive_force", "-K_D s^2"),
    ("adaptive_force_unknown_stiffness", "-K_D s^2"),
    ("computed_torque", "-edot^T K_D edot"),
    ("linear_mrac", "-e^T Q e"),
])
def test_certificate_holds(certs, name, Vdot):
    c = certs[name]
    assert c.kind == "certificate"
    assert c.holds and c.accepted, c.refused_by
    assert c.Vdot == Vdot == c.expected and c.residual == "0"
    assert c.holds_explicit in (True, None)
    assert all(lem.holds for lem in c.lemmas)


def test_explicit_cross_check_ran_on_the_joint_space_certificates(certs):
    """End to end on derive/'s H, C, G, D (not only on the lemma-backed symbols)."""
    for name in ("pd_gravity_compensated", "pd_uncompensated", "adaptive_joint_space", "computed_torque",
                 "adaptive_joint_space_no_friction", "adaptive_paper_printed_s", "adaptive_paper_s_consistent"):
        assert certs[name].holds_explicit is not None, name
        assert certs[name].holds_explicit is certs[name].holds, name
    for name in ("adaptive_paper_eq11", "adaptive_wrong_sign", "adaptive_non_skew_coriolis"):
        assert certs[name].holds_explicit is False, name


def test_the_proofs_use_the_derived_properties(certs):
    used = {lem.name for lem in certs["adaptive_joint_space"].lemmas}
    assert {"skew", "H_symmetric", "regressor[H+C+G+D]"} <= used
    ops = {lem.name: lem.holds for lem in certs["adaptive_operational_space"].lemmas}
    assert ops["skew"] and ops["task_dynamics"] and ops["regressor[H+C+G]"]
    if (ROOT / "derive" / "opspace.py").is_file():
        assert ops["opspace_definitions"], "derive/opspace.py's M_x, V_x differ from J^-T H J^-1, ..."


def test_conditions_are_records_for_all_gains(certs):
    assert conditions(certs["adaptive_joint_space"]) >= {
        ("K_D + D", "positive definite"), ("Gamma", "symmetric positive definite"), ("-lam", "Hurwitz")}
    assert conditions(certs["pd_gravity_compensated"]) >= {
        ("K_P", "symmetric positive definite"), ("K_D + D", "positive definite"), ("G_hat", "equal")}
    assert ("lambda", "> 0") in conditions(certs["adaptive_force"])
    assert ("A_e", "Hurwitz") in conditions(certs["computed_torque"])
    # Gains are symbols: nothing about them is assumed, so these are open obligations.
    for cond in certs["adaptive_joint_space"].conditions:
        assert cond.status == "open"
    rec = certs["adaptive_joint_space"].conditions[0].record()
    assert rec["matrix"] == "K_D + D" and rec["requirement"] == "positive definite"


def test_uncompensated_pd_proves_the_shifted_equilibrium(certs):
    """Without G in the law, V needs the potential energy; what it proves is convergence to
    K_P (q* - q_d) + G(q*) = 0, unique when min eig K_P exceeds a bound on ||dG/dq||."""
    c = certs["pd_uncompensated"]
    assert "U(q)" in c.V and "shifted" in c.proves and "NOT prove q -> q_d" in c.proves
    bound = next(x for x in c.conditions if x.requirement == "min eigenvalue >")
    expr = sp.sympify(dict(bound.extra)["bound"])
    m1, m2, L1, lc1, lc2, g = sp.symbols("m1 m2 L1 lc1 lc2 g", positive=True)
    expected = g * sp.sqrt((m1 * lc1 + m2 * L1 + m2 * lc2) ** 2 + 3 * (m2 * lc2) ** 2)
    subs = {s: sp.Symbol(s.name, positive=True) for s in expr.free_symbols}
    assert sp.simplify(expr.xreplace(subs) - expected) == 0


# -- what the paper printed ---------------------------------------------------------------------------
def test_eq11_C_term_is_refused(certs):
    c = certs["adaptive_paper_eq11"]
    assert c.expected == "-s^T (K_D + D + C) s"
    assert not c.holds and not c.accepted
    assert c.residual == "s^T C s" and c.Vdot == "-s^T (K_D + D) s"


def test_eq15_V_x_term_is_refused(certs):
    c = certs["adaptive_operational_space_paper_eq15"]
    assert not c.accepted and c.residual == "s_x^T V_x s_x"


def test_eq8_printed_sign_is_refused(certs):
    """s = edot - lambda e with qrd = qd_d - lambda e (as printed): s != qd - qrd."""
    c = certs["adaptive_paper_printed_s"]
    assert not c.accepted
    assert c.residual == "-2 s^T (H lam) edot - 2 s^T (C lam) e - 2 s^T (D lam) e"


def test_eq8_sign_made_consistent_is_refused_by_its_condition(certs):
    """With qrd = qd_d + lambda e the identity holds, but e = (sI - lambda)^-1 s is unstable for the
    paper's lambda > 0: the condition is refuted from lambda's sign alone."""
    c = certs["adaptive_paper_s_consistent"]
    assert c.holds and not c.accepted
    assert c.refused_by == ["lam Hurwitz: refuted"]


def test_eq4_without_gravity_holds_only_for_g_zero(certs):
    c = certs["pd_paper_eq4_with_gravity"]
    assert not c.holds and c.residual == "-qd^T G"
    assert [h.record()["matrix"] for h in c.holds_when] == ["G"]


# -- broken variants: refused, the offending term shown -------------------------------------------------
@pytest.mark.parametrize("name, residual", [
    ("adaptive_wrong_sign", "2 theta_tilde^T Y^T s"),
    ("adaptive_no_coriolis_in_controller", "-s^T C qrd"),
    ("adaptive_non_skew_coriolis", "1/2 s^T (Hdot - 2 C') s"),
    ("pd_nonsymmetric_KP", "1/2 e^T (K_P - K_P^T) qd"),
    ("adaptive_force_wrong_sign", "2 theta_tilde Y s"),
    ("adaptive_force_unknown_stiffness_wrong_sign", "2 theta_tilde Y s"),
])
def test_broken_variant_is_refused(certs, name, residual):
    c = certs[name]
    assert c.kind == "broken" and not c.holds and not c.accepted
    assert c.residual == residual
    assert any(residual in r for r in c.refused_by)


def test_friction_left_out_of_theta(certs):
    c = certs["adaptive_joint_space_no_friction"]
    assert not c.holds and c.residual == "-s^T D qrd"
    assert c.Vdot == "-s^T (K_D + D) s - s^T D qrd"
    assert [h.record() for h in c.holds_when][0]["matrix"] == "D"   # accepted only for D = 0


def test_non_skew_factorization_has_the_same_torques_but_fails_the_lemma(der):
    """C' qd = C qd, yet Hdot - 2C' is not skew: the skew lemma fails and is not used."""
    c, dyn = der.chain, der.dynamics
    Cp = coriolis_without_skew(der)
    ring = TrigRing.of(c.q)
    assert ring.is_zero((Cp - dyn.C) * c.qd)
    model = abstract_model(der, Cp)
    assert not model.lemma("skew").holds and model.lemma("skew").residual != "0"
    assert abstract_model(der).lemma("skew").holds


def test_task_space_lemmas_can_fail(der):
    """V_x without its -H J^-1 Jdot term: the equivalence and skew lemmas are refused."""
    lemmas = {lem.name: lem.holds for lem in task_space(der, True).lemmas}
    assert not lemmas["skew"] and not lemmas["task_dynamics"]
    assert lemmas["H_symmetric"]


def test_hybrid_limits(certs):
    assert certs["hybrid_adaptive_pid"].residual == "s^T u_pid"
    assert certs["hybrid_linear_mrac_pid"].residual == "2 b e^T P B u_pid"


def test_every_entry_has_the_verdict_its_kind_demands(certs):
    for c in certs.values():
        if c.kind == "certificate":
            assert c.accepted, (c.name, c.refused_by)
        if c.kind == "broken":
            assert not c.accepted, c.name
    assert [e.name for e in ENTRIES] == list(certs)


# -- the engine itself ----------------------------------------------------------------------------------
def test_checker_reports_a_wrong_expected_value(der):
    """Hand the engine a wrong claim (Vdot = -s^T K_D s, friction forgotten): refused, and the
    residual named -s^T D s."""
    model = abstract_model(der)
    chk = adaptive(model, friction_in_theta=True)
    S, K_D = ("s", chk.named["s"]), chk.named["K_D"]
    wrong = -quad(S, ("K_D", K_D))
    res = check_lyapunov(model, chk.V.expr, chk.tau, chk.flow, wrong, [quad(S, ("D", model.D))], chk.varying)
    assert not res.holds
    assert res.residual_named.text == "-s^T D s"
    right = check_lyapunov(model, chk.V.expr, chk.tau, chk.flow, -quad(S, ("K_D + D", K_D + model.D)), (),
                           chk.varying)
    assert right.holds


def test_a_V_with_a_varying_symbol_is_rejected(der):
    """V may not contain C(q, qd) (its derivative is unknown to the abstract model)."""
    model = abstract_model(der)
    chk = pd(model)
    with pytest.raises(CertificateError, match="C11"):
        check_lyapunov(model, chk.V.expr + model.C[0, 0], chk.tau, chk.flow, chk.expected, (), ())


def test_normal_form_and_sparse_polynomials_agree():
    q1, q2, a = sp.symbols("q1 q2 a", real=True)
    ring = TrigRing.of([q1, q2])
    assert ring.is_zero(sp.sin(q1) ** 2 + sp.cos(q1) ** 2 - 1)
    assert ring.is_zero(a * sp.cos(q1 + q2) - a * (sp.cos(q1) * sp.cos(q2) - sp.sin(q1) * sp.sin(q2)))
    assert not ring.is_zero(sp.cos(q1 + q2) - sp.cos(q1) * sp.cos(q2))
    assert ring.is_zero((sp.sin(q2) ** 2 - 1 + sp.cos(q2) ** 2) / (a * sp.sin(q2) ** 3))
    expr = sp.expand((sp.sin(q1) + 2 * sp.cos(q2) * a) ** 3 * sp.sin(q1) ** 2)
    ctx = PolyContext({*ring.S, *ring.C, a}, ring)
    assert ctx.reduce(ctx(ring.to_ring(expr))).as_expr() - ring.normal_form(expr) == 0


def test_express_names_a_residual_and_refuses_what_it_cannot_name():
    x, y = sp.symbols("x y", real=True)
    basis = [Term.named("x^2", x**2), Term.named("x y", x * y)]
    ctx = PolyContext({x, y}, TrigRing.of(()))

    def to_poly(e):
        return ctx(e)
    assert express(3 * x**2 - x * y / 2, basis, to_poly).text == "3 x^2 - 1/2 x y"
    assert express(y**2, basis, to_poly) is None


def test_decide():
    lam = sp.Symbol("lambda", positive=True)
    assert decide(-lam * sp.eye(2), "Hurwitz") is True
    assert decide(lam * sp.eye(2), "Hurwitz") is False
    assert decide(sp.Matrix([[sp.Symbol("k", real=True)]]), "Hurwitz") is None


def test_explicit_model_is_the_derivation(der):
    m = explicit_model(der)
    ring = m.ring
    assert ring.is_zero(m.H - ring.to_ring(der.dynamics.H))
    assert all(lem.holds for lem in m.lemmas)


# -- generated/rr/certificates.json --------------------------------------------------------------------
def test_json_records_are_machine_checkable(certs):
    doc = json.loads(dumps(certificates_document(list(certs.values()))))
    rec = doc["certificates"]["adaptive_joint_space"]
    assert {"matrix": "K_D + D", "requirement": "positive definite"}.items() <= rec["conditions"][0].items()
    assert rec["holds"] is True and rec["Vdot"] == "-s^T (K_D + D) s"
    for cert in doc["certificates"].values():
        for cond in cert["conditions"] + cert["holds_when"]:
            assert cond["requirement"] in doc["requirements"]


def test_certificates_ship_with_rr_only():
    """The certificates are proved on the RR derivation and ship in the folder of the robot 'rr' only.
    That generated/rr/certificates.json is what derive writes today, from any hash seed, is
    tests/test_generated_fresh.py's comparison of the whole regenerated tree."""
    committed = ROOT / "generated" / "rr" / FILENAME
    assert committed.is_file(), "generated/rr/certificates.json is missing: run `make derive`"
    others = sorted(p.parent.name for p in (ROOT / "generated").glob(f"*/{FILENAME}"))
    assert others == ["rr"], f"certificates.json in robot folders other than rr/: {others}"


def test_simplify_agrees_with_the_normal_form(der):
    """The style guide's form: simplify(Vdot - expected) == 0, and for eq. 11 the residual is s^T C s."""
    model = abstract_model(der)
    chk = pd(model)
    res = check_lyapunov(model, chk.V.expr, chk.tau, chk.flow, chk.expected, (), ())
    assert sp.simplify(res.Vdot_poly.as_expr() - chk.expected.expr) == 0
    chk = adaptive(model, friction_in_theta=True, expected_with="C")
    res = check_lyapunov(model, chk.V.expr, chk.tau, chk.flow, chk.expected, (), chk.varying)
    s = chk.named["s"]
    assert sp.simplify(res.residual - (s.T * model.C * s)[0, 0]) == 0
    assert sp.simplify(res.residual) != 0


def test_unknown_stiffness_force_law_assumes_nothing_about_k_e(certs):
    """The law on the measured force holds for every m, k_e: no model condition (k_e known, k_e equal
    to the plant's) is among its obligations, unlike the known-k_e law."""
    kinds = [r for r in (c.record() for c in certs["adaptive_force_unknown_stiffness"].conditions) if "model" in r]
    assert not kinds
    assert any("model" in c.record() for c in certs["adaptive_force"].conditions)
