"""The certificates of the paper's controllers, and the variants the checker must refuse.

Each builder takes a MechanicalModel (abstract: the proof, with named residuals; explicit: the
same identity end to end on derive/'s H, C, G, D) and returns the pieces of one check.  Gains are
symbols, so a certificate is for all gains; what the gains must satisfy is returned as conditions:
    K_D, lam : general n x n (entries K_D12, lam21, ...)
    K_P      : symmetric n x n (the identity needs K_P = K_P^T)
    Gamma    : symmetric p x p, used through z = Gamma^-1 theta_tilde (below)
Adaptive laws.  With theta_tilde = Gamma z (Gamma invertible), 1/2 theta_tilde^T Gamma^-1 theta_tilde
= 1/2 z^T Gamma z and theta_hat_dot = -Gamma Y^T s  <=>  z_dot = -Y^T s: V and the closed loop are
polynomial in Gamma's entries, so the identity is proved for every symmetric Gamma, not only for a
diagonal one.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import sympy as sp

from .algebra import Term, ddt
from .core import condition
from .models import MechanicalModel


def sym(name, **kw):
    return sp.Symbol(name, real=True, **kw)


def general(name, n, m=None):
    m = n if m is None else m
    return sp.Matrix(n, m, lambda i, j: sym(f"{name}{i + 1}{j + 1}"))


def symmetric(name, n):
    return sp.Matrix(n, n, lambda i, j: sym(f"{name}{min(i, j) + 1}_{max(i, j) + 1}"))


def vector(name, n):
    return sp.Matrix(sp.symbols(f"{name}1:{n + 1}", real=True))


def scalar(M) -> sp.Expr:
    return sp.Matrix(M)[0, 0]


def paren(text: str) -> str:
    return f"({text})" if " " in text else text


def quad(x, M, y=None) -> Term:
    """x^T M y as a named term; x, y = (text, vector), M = (text, matrix) or None."""
    y = x if y is None else y
    if M is None:
        return Term.named(f"{x[0]}^T {y[0]}", scalar(x[1].T * y[1]))
    return Term.named(f"{x[0]}^T {paren(M[0])} {y[0]}", scalar(x[1].T * M[1] * y[1]))


@dataclass
class Check:
    """The pieces of one Lyapunov check (built per model)."""

    V: Term
    tau: sp.Matrix
    flow: dict
    expected: Term
    basis: list
    varying: set = field(default_factory=set)
    conditions: list = field(default_factory=list)
    holds_when: list = field(default_factory=list)   # (Condition, substitution making the residual vanish)
    lemmas: list = field(default_factory=list)
    mechanical: bool = True
    Y: sp.Matrix | None = None                        # the controller's regressor (abstract symbols or explicit)
    named: dict = field(default_factory=dict)         # the vectors and gains by name (s, e, K_D, ...)


def desired(n, name="q"):
    """q_d, qd_d, qdd_d (time-varying references) and their flow."""
    q_d, qd_d, qdd_d, qddd_d = (vector(f"{name}{k}_d", n) for k in ("", "d", "dd", "ddd"))
    flow = {**dict(zip(q_d, qd_d)), **dict(zip(qd_d, qdd_d)), **dict(zip(qdd_d, qddd_d))}
    return q_d, qd_d, qdd_d, flow


def _D_text(model):
    return model.names.get("D", "D")


# -- joint-space (and task-space) adaptive control, eqs. 6-11 and 14-15 -------------------------------
def adaptive(model: MechanicalModel, *, friction_in_theta=True, law_sign=-1, printed_s=False,
             paper_s_consistent=False, regressor_terms=None, u_extra=False, lam_scalar=False,
             expected_with=None, v="s", environment=False):
    """Slotine-Li: tau = Y theta_hat - K_D s, theta_hat_dot = -Gamma Y^T s (docs/design.md 3);
    V = 1/2 (s^T H s + theta_tilde^T Gamma^-1 theta_tilde).

    printed_s: the paper's printed s = edot - lambda e with qrd = qd_d - lambda e (as printed, so
    s != qd - qrd); paper_s_consistent: s = edot - lambda e with qrd = qd_d + lambda e;
    regressor_terms: what the controller's Y reconstructs (default H, C, G and D if friction_in_theta);
    u_extra: a torque u_pid added to the law (the hybrid PID + MRAC); expected_with: an extra matrix
    inside the expected -s^T (K_D + D + X) s (the paper's eq. 11 / eq. 15); environment: a contact
    force F_env on the plant that the law compensates with its own model F_env_hat (the arm on a
    wall), so the plant sees F_env - F_env_hat besides the law."""
    n = model.n
    N = model.names
    Hn, Cn = N.get("H", "H"), N.get("C", "C")
    q, qd = model.q, model.qd
    coord = str(q[0])[:-1]
    q_d, qd_d, qdd_d, dflow = desired(n, coord)
    if lam_scalar:
        lam_s = sym("lambda", positive=True)
        lam = lam_s * sp.eye(n)
    else:
        lam = general("lam", n)
    K_D = general("K_D", n)
    e, ed = q - q_d, qd - qd_d
    if printed_s:
        s = ed - lam * e
        qrd = qd_d - lam * e
    elif paper_s_consistent:
        s = ed - lam * e
        qrd = qd_d + lam * e
    else:
        s = ed + lam * e
        qrd = qd_d - lam * e
    qrdd = ddt(qrd, {**dict(zip(q, qd)), **dflow})
    terms = regressor_terms or (("H", "C", "G", "D") if friction_in_theta else ("H", "C", "G"))
    reg = model.regressor(qrd, qrdd, terms)
    p = reg.Y.cols
    # The explicit cross-check uses a diagonal Gamma (the abstract proof has the general one).
    Gamma = symmetric("Gamma", p) if model.kind == "abstract" else sp.diag(*[sym(f"Gamma{k + 1}_{k + 1}") for k in range(p)])
    z = vector("z", p)
    tau = reg.Y_theta + reg.Y * Gamma * z - K_D * s
    u = vector("u_pid", n)
    if u_extra:
        tau = tau + u
    f_env = vector("F_env_err", n)
    if environment:
        tau = tau + f_env
    flow = {**dflow, **dict(zip(z, law_sign * reg.Y.T * s))}
    S = (v, s)
    V = sp.Rational(1, 2) * quad(S, (Hn, model.H)) + sp.Rational(1, 2) * Term.named(
        "theta_tilde^T Gamma^-1 theta_tilde", scalar(z.T * Gamma * z))
    Dn = _D_text(model)
    has_D = model.D != sp.zeros(n, n)
    KDD = ("K_D + " + Dn, K_D + model.D) if has_D else ("K_D", K_D)
    if expected_with == "C":
        expected = -quad(S, (KDD[0] + f" + {Cn}", KDD[1] + model.C))
    else:
        expected = -quad(S, KDD)
    Hdot = model.Hdot
    basis = [
        quad(S, KDD),
        quad(S, (Cn, model.C)),
        quad(S, (Dn, model.D), ("qrd", qrd)) if has_D else None,
        quad(S, (Cn, model.C), ("qrd", qrd)),
        Term.named(f"theta_tilde^T Y^T {v}", scalar(z.T * Gamma * reg.Y.T * s)),
        quad(S, (f"{Hn}dot - 2 {Cn}", Hdot - 2 * model.C)),
        quad(S, None, ("u_pid", u)) if u_extra else None,
        quad(S, None, ("(F_env - F_env_hat)", f_env)) if environment else None,
    ]
    if printed_s or paper_s_consistent:
        basis += [quad(S, (f"{Hn} lam", model.H * lam), ("edot", ed)),
                  quad(S, (f"{Cn} lam", model.C * lam), ("e", e))]
        if has_D:
            basis.append(quad(S, (f"{Dn} lam", model.D * lam), ("e", e)))
    basis = [b for b in basis if b is not None]
    conds = [
        condition("matrix", f"K_D + {Dn}" if has_D else "K_D", "positive definite",
                  f"Vdot = -{v}^T (K_D{' + ' + Dn if has_D else ''}) {v} <= 0, = 0 only at {v} = 0", None),
        condition("matrix", "Gamma", "symmetric positive definite", "V >= 0, radially unbounded in theta_tilde"),
        condition("matrix", "H" if Hn == "H" else "M_x", "positive definite",
                  "V >= 0 (kinetic energy: holds for every physical arm)" if Hn == "H"
                  else "V >= 0: M_x = J^-T H J^-1 > 0 where J is nonsingular"),
    ]
    if paper_s_consistent:
        conds.append(condition("matrix", "lam", "Hurwitz",
                               "e = (sI - lam)^-1 s: s -> 0 gives e -> 0 only if this filter is stable "
                               "(here edot = +lambda e + s with lambda > 0 as the paper states)", lam))
    else:
        conds.append(condition("matrix", "-lam", "Hurwitz",
                               f"edot = -lam e + {v}: {v} -> 0 gives e, edot -> 0 (lam = lambda I: lambda > 0)",
                               -lam))
    conds.append(condition("trajectory", f"{coord}_d, {coord}d_d, {coord}dd_d", "bounded",
                           f"then {v}dot is bounded, {v} uniformly continuous, and Barbalat's lemma gives {v} -> 0"))
    if Hn != "H":
        conds.append(condition("trajectory", "J(q)", "nonsingular along the motion",
                               "M_x, V_x, G_x and Y_x contain J^-1 (det J = L1 L2 sin q2)"))
        conds.append(condition("matrix", "D", "zero", "eq. 13 has no joint friction and theta no d1, d2: "
                               "the plant must be frictionless"))
    holds_when = []
    if has_D and "D" not in terms:
        holds_when.append((condition("matrix", Dn, "zero", "the term -s^T D qrd is sign-indefinite: "
                                     "without friction in theta, the plant must be frictionless"),
                           {d: 0 for d in model.D.free_symbols}))
    if u_extra:
        holds_when.append((condition("matrix", "u_pid", "zero", "the certificate covers the adaptive "
                                     "torque alone; an added PID torque is not part of it"),
                           {ui: 0 for ui in u}))
    if environment:
        holds_when.append((condition("model", "k_e, wall_x", "equal", "the law cancels the wall's force "
                                     "k_e (x - x_w)^+ with its own k_e and x_w: exact only when they are the plant's",
                                     parameters=["k_e", "wall_x"]), {fi: 0 for fi in f_env}))
    return Check(V=V, tau=tau, flow=flow, expected=expected, basis=basis, varying=set(reg.Y) | set(u) | set(f_env),
                 conditions=conds, holds_when=holds_when, lemmas=[reg.lemma], Y=reg.Y,
                 named={"s": s, "e": e, "edot": ed, "qrd": qrd, "K_D": K_D, "lam": lam, "Gamma": Gamma, "z": z})


# -- PD regulation, eqs. 1-4 ---------------------------------------------------------------------------
def pd(model: MechanicalModel, *, gravity_compensation=True, potential_in_V=None, symmetric_KP=True):
    """tau = -K_P e - K_D qd (+ G(q)),  e = q - q_d, q_d constant;
    V = 1/2 qd^T H qd + 1/2 e^T K_P e (+ U(q), the potential energy, without compensation)."""
    n = model.n
    q, qd = model.q, model.qd
    q_d = vector("q_d", n)
    K_P = symmetric("K_P", n) if symmetric_KP else general("K_P", n)
    K_D = general("K_D", n)
    e = q - q_d
    tau = -K_P * e - K_D * qd + (model.G if gravity_compensation else sp.zeros(n, 1))
    if potential_in_V is None:
        potential_in_V = not gravity_compensation
    QD = ("qd", qd)
    V = sp.Rational(1, 2) * quad(QD, ("H", model.H)) + sp.Rational(1, 2) * quad(("e", e), ("K_P", K_P))
    if potential_in_V:
        V = V + Term.named("U(q)", model.U)
    KDD = ("K_D + D", K_D + model.D)
    expected = -quad(QD, KDD)
    basis = [quad(QD, KDD), quad(QD, None, ("G", model.G)),
             quad(("e", e), ("K_P - K_P^T", K_P - K_P.T), QD)]
    conds = [condition("matrix", "K_P", "symmetric positive definite",
                       "V >= 0 (with compensation: V = 0 only at qd = 0, e = 0)" if gravity_compensation else
                       "the spring potential 1/2 e^T K_P e"),
             condition("matrix", "K_D + D", "positive definite", "Vdot = -qd^T (K_D + D) qd <= 0, = 0 only at qd = 0")]
    holds_when = []
    if not gravity_compensation and not potential_in_V:
        holds_when.append((condition("matrix", "G", "zero", "eq. 2 has no potential energy: eq. 4 needs no "
                                     "gravity (g = 0, the horizontal arm of eqs. 19-20)"),
                           {gi: 0 for gi in model.G.free_symbols} if model.kind == "abstract"
                           else {sp.Symbol("g", nonnegative=True): 0}))
    return Check(V=V, tau=tau, flow={**dict(zip(q_d, [0] * n))}, expected=expected, basis=basis,
                 conditions=conds, holds_when=holds_when)


# -- computed torque (VI.B) ----------------------------------------------------------------------------
def computed_torque(model: MechanicalModel):
    """tau = H (qdd_d - K_D edot - K_P e) + C qd + D qd + G with the exact model, so
    edd + K_D edot + K_P e = 0;  V = 1/2 edot^T edot + 1/2 e^T K_P e,  Vdot = -edot^T K_D edot."""
    n = model.n
    q, qd = model.q, model.qd
    q_d, qd_d, qdd_d, dflow = desired(n, "q")
    K_P, K_D = symmetric("K_P", n), general("K_D", n)
    e, ed = q - q_d, qd - qd_d
    tau = model.H * (qdd_d - K_D * ed - K_P * e) + (model.C + model.D) * qd + model.G
    ED = ("edot", ed)
    V = sp.Rational(1, 2) * quad(ED, None) + sp.Rational(1, 2) * quad(("e", e), ("K_P", K_P))
    expected = -quad(ED, ("K_D", K_D))
    conds = [condition("matrix", "K_P", "symmetric positive definite", "V >= 0, = 0 only at e = edot = 0"),
             condition("matrix", "K_D", "positive definite", "Vdot = -edot^T K_D edot <= 0; LaSalle: e, edot -> 0"),
             condition("matrix", "A_e", "Hurwitz", "A_e = [[0, I], [-K_P, -K_D]]: x = (e, edot) -> 0 "
                       "exponentially; V = x^T P x with A_e^T P + P A_e = -I (numeric, rrarm.control.lyapunov.lyapunov_P)")]
    return Check(V=V, tau=tau, flow=dflow, expected=expected, basis=[quad(ED, ("K_D", K_D))],
                 conditions=conds)


# -- force control, eqs. 16-18 ------------------------------------------------------------------------
def force_model():
    """1-DOF m xdd + k_e x = f (eq. 16) as a MechanicalModel: H = [m], C = 0, D = 0, G = k_e x."""
    from .algebra import TrigRing
    from .models import MechanicalModel
    x, xd, xdd = sym("x"), sym("xd"), sym("xdd")
    m, k_e = sp.Symbol("m", positive=True), sp.Symbol("k_e", real=True)
    return MechanicalModel(
        kind="explicit", ring=TrigRing.of(()), q=sp.Matrix([x]), qd=sp.Matrix([xd]), qdd=sp.Matrix([xdd]),
        H=sp.Matrix([[m]]), C=sp.zeros(1, 1), G=sp.Matrix([k_e * x]), D=sp.zeros(1, 1),
        U=k_e * x**2 / 2, flow={x: xd, xd: xdd}, varying=frozenset(), lemmas=(), regressor=None)


def force(model: MechanicalModel, *, law_sign=-1):
    """theta = m (unknown; Table I), k_e known.  x_d = f_d / k_e, e = x - x_d, s = edot + lambda e,
    xrdd = xdd_d - lambda edot, Y = xrdd:   f = Y theta_hat + k_e x - K_D s,  theta_hat_dot = -gamma Y s.
    Then m sdot = Y theta_tilde - K_D s and V = 1/2 (m s^2 + theta_tilde^2 / gamma)."""
    x, xd = model.q[0], model.qd[0]
    m, k_e = model.H[0, 0], model.G[0].coeff(x)
    x_d, xd_d, xdd_d, xddd_d = sym("x_d"), sym("xd_d"), sym("xdd_d"), sym("xddd_d")
    lam, K_D, gamma, z = sym("lambda"), sym("K_D"), sym("gamma"), sym("z")
    e, ed = x - x_d, xd - xd_d
    s = ed + lam * e
    xrdd = xdd_d - lam * ed
    Y = xrdd
    tau = sp.Matrix([Y * (m + gamma * z) + k_e * x - K_D * s])
    flow = {x_d: xd_d, xd_d: xdd_d, xdd_d: xddd_d, z: law_sign * Y * s}
    V = sp.Rational(1, 2) * Term.named("m s^2", m * s**2) + sp.Rational(1, 2) * Term.named(
        "theta_tilde^2 / gamma", gamma * z**2)
    expected = -Term.named("K_D s^2", K_D * s**2)
    basis = [Term.named("K_D s^2", K_D * s**2), Term.named("theta_tilde Y s", gamma * z * Y * s)]
    conds = [condition("gain", "K_D", "> 0", "Vdot = -K_D s^2 <= 0"),
             condition("gain", "gamma", "> 0", "V >= 0"),
             condition("gain", "lambda", "> 0", "edot = -lambda e + s: s -> 0 gives e -> 0, so the contact "
                       "force k_e x -> f_d"),
             condition("gain", "m", "> 0", "V >= 0 (a mass)", sp.Matrix([[m]])),
             condition("model", "k_e", "equal", "the law cancels the spring force with the k_e it knows; "
                       "another plant k_e leaves (k_e - k_e_hat) x in the error dynamics", parameters=["k_e"])]
    return Check(V=V, tau=tau, flow=flow, expected=expected, basis=basis, conditions=conds)


def force_unknown_stiffness_model():
    """Eq. 16 in force coordinates, with the contact force z = f_e = k_e x measured:
    (m / k_e) zdd + z = f -- eq. 16 with unit stiffness and the unknown a = m / k_e as its mass."""
    model = force_model()
    z, zd, zdd = sym("z_f"), sym("zd_f"), sym("zdd_f")
    a = sp.Symbol("a", positive=True)
    return replace(model, q=sp.Matrix([z]), qd=sp.Matrix([zd]), qdd=sp.Matrix([zdd]), H=sp.Matrix([[a]]),
                   G=sp.Matrix([z]), U=z**2 / 2, flow={z: zd, zd: zdd})


def force_unknown_stiffness(model: MechanicalModel, *, law_sign=-1):
    """theta = a = m / k_e, both m and k_e unknown: `force` in the measured force z, with z_d = f_d,
    s = zdot_e + lambda z_e, Y = zrdd:  f = Y theta_hat + z - K_D s,  theta_hat_dot = -gamma Y s;
    V = 1/2 (a s^2 + theta_tilde^2 / gamma),  Vdot = -K_D s^2.  No belief about k_e is involved,
    so the model condition of `force` does not apply."""
    check = force(model, law_sign=law_sign)
    check.conditions = [c for c in check.conditions if c.kind != "model"]
    return check


# -- state-feedback MRAC of the linear plant (VI.C, eqs. 24-25) ------------------------------------
def linear_mrac(*, with_pid=False, law_sign=-1):
    """Per joint: e = x - x_m, edot = A_m e + B b (theta_tilde^T phi (+ u_pid)),
    theta_tilde_dot = -gamma phi B^T P e (k_dot = -gamma phi eps, eps = e^T P B), with
    A_m^T P + P A_m = -Q.  V = e^T P e + (b / gamma) theta_tilde^T theta_tilde, Vdot = -e^T Q e."""
    a1, a0 = sym("a_m1"), sym("a_m0")
    A = sp.Matrix([[0, 1], [-a0, -a1]])
    B = sp.Matrix([0, 1])
    P = symmetric("P", 2)
    Q = -(A.T * P + P * A)
    b, gamma = sym("b"), sym("gamma")
    # theta_tilde = gamma z: (b / gamma) theta_tilde^T theta_tilde = b gamma z^T z, polynomial.
    e, z, phi = vector("e", 2), vector("z", 3), vector("phi", 3)
    th = gamma * z
    u = sym("u_pid")
    v = scalar(th.T * phi) + (u if with_pid else 0)
    flow = {**dict(zip(e, A * e + B * b * v)), **dict(zip(z, law_sign * phi * scalar(B.T * P * e)))}
    V = quad(("e", e), ("P", P)) + Term.named("(b / gamma) theta_tilde^T theta_tilde", b * gamma * scalar(z.T * z))
    expected = -quad(("e", e), ("Q", Q))
    basis = [quad(("e", e), ("Q", Q)), Term.named("b e^T P B u_pid", b * scalar(e.T * P * B) * u),
             Term.named("b e^T P B theta_tilde^T phi", b * scalar(e.T * P * B) * scalar(th.T * phi))]
    conds = [condition("matrix", "P", "symmetric positive definite",
                       "V >= 0; P solves A_m^T P + P A_m = -Q (exists, P > 0, iff A_m is Hurwitz)"),
             condition("matrix", "Q", "symmetric positive definite", "Vdot = -e^T Q e <= 0, = 0 only at e = 0"),
             condition("gain", "gamma", "> 0", "V >= 0"),
             condition("gain", "b", "> 0", "the sign of the plant's high-frequency gain is known (V >= 0)")]
    holds_when = [(condition("matrix", "u_pid", "zero", "the PID torque enters the error equation beside "
                             "theta_tilde^T phi; nothing in V absorbs it"), {u: 0})] if with_pid else []
    return Check(V=V, tau=sp.zeros(0, 1), flow=flow, expected=expected, basis=basis,
                 varying={*phi, u}, conditions=conds, holds_when=holds_when, mechanical=False)
