"""A Lyapunov certificate: a controller law, a candidate V, the closed loop it is checked on, and
what comes out -- the derived Vdot, whether it equals the expected one exactly, the residual when
it does not (named by the terms it is made of), and the proof obligations on the gains.

    Vdot = dV/dx . f(x)   along   H(q) qdd = tau - C qd - D qd - G,   other states by their laws

Vdot is affine in qdd: Vdot = a^T qdd + b, a = dV/dqd.  qdd is eliminated without dividing by H:
if H w = a has a polynomial solution w (e.g. a = H s gives w = s) then a^T qdd = w^T H qdd =
w^T (tau - C qd - D qd - G); else if H g = tau - ... has one (computed torque: the law contains
H), a^T qdd = a^T g; else Vdot is reported over the common denominator det H.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .algebra import CertificateError, PolyContext, Term, TrigRing, express
from .models import MechanicalModel

# The requirement vocabulary of a condition (rrarm/stability/certificates.py evaluates each with numbers).
REQUIREMENTS = ("positive definite", "positive semidefinite", "symmetric positive definite", "> 0",
                "Hurwitz", "zero", "min eigenvalue >", "equal", "bounded", "nonsingular along the motion",
                "positive real", "strictly positive real")


@dataclass(frozen=True)
class Condition:
    """One proof obligation, as a machine-checkable record.

    subject: what it is about, in the names rrarm/stability/certificates.py knows (K_D, D, lam, Gamma, K_P, A_m, ...);
    kind: "matrix" | "gain" | "model" | "trajectory"; status: the symbolic verdict from the
    symbols' assumptions alone -- "proved", "refuted", or "open" (to be checked with a scenario's
    numbers)."""

    kind: str
    subject: str
    requirement: str
    why: str
    status: str = "open"
    extra: tuple = ()          # sorted (key, value) pairs: "bound", "parameters", ...

    def __post_init__(self):
        if self.requirement not in REQUIREMENTS:
            raise ValueError(f"unknown requirement {self.requirement!r}")

    def record(self) -> dict:
        out = {self.kind: self.subject, "requirement": self.requirement, "why": self.why, "symbolic": self.status}
        out.update(dict(self.extra))
        return out


def decide(M, requirement: str):
    """True / False / None (undecided) from the entries' assumptions, for a few decidable shapes:
    a diagonal matrix is Hurwitz when every diagonal entry is negative, positive definite when
    every one is positive."""
    M = sp.Matrix(M) if not isinstance(M, sp.MatrixBase) else M
    if not M.is_diagonal():
        return None
    if requirement == "Hurwitz":
        signs = [sp.sympify(x).is_negative for x in M.diagonal()]
    elif requirement in ("positive definite", "symmetric positive definite", "> 0"):
        signs = [sp.sympify(x).is_positive for x in M.diagonal()]
    else:
        return None
    if all(s is True for s in signs):
        return True
    if any(s is False for s in signs):
        return False
    return None


def condition(kind, subject, requirement, why, value=None, **extra) -> Condition:
    status = "open"
    if value is not None:
        verdict = decide(value, requirement)
        status = {True: "proved", False: "refuted", None: "open"}[verdict]
    return Condition(kind, subject, requirement, why, status, tuple(sorted(extra.items())))


@dataclass(frozen=True)
class LyapunovResult:
    ctx: PolyContext           # the polynomial context the identity was decided in
    Vdot_poly: object          # the derived Vdot (normal form), times `denominator`
    residual_poly: object      # Vdot - expected, times `denominator` (0 when the identity holds)
    denominator: sp.Expr       # 1, or det H when qdd could not be eliminated polynomially
    holds: bool
    Vdot_named: Term | None
    residual_named: Term | None

    @property
    def residual(self) -> sp.Expr:
        return self.residual_poly.as_expr()

    def vanishes_when_zero(self, symbols) -> bool:
        """Does the residual vanish identically once ``symbols`` are set to 0?"""
        idx = [self.ctx.index[x] for x in symbols if x in self.ctx.index]
        kept = {m: c for m, c in self.residual_poly.items() if all(m[i] == 0 for i in idx)}
        return not self.ctx.reduce(self.ctx.R.from_dict(kept)) if kept else True


def _symbols(*items) -> set:
    out = set()
    for it in items:
        if isinstance(it, dict):
            out |= _symbols(*it.keys(), *it.values())
        elif isinstance(it, (list, tuple, set, frozenset)):
            out |= _symbols(*it)
        elif isinstance(it, Term):
            out |= _symbols(*(e for _, _, e in it.parts))
        elif it is not None:
            out |= sp.sympify(it).free_symbols
    return out


def check_lyapunov(model: MechanicalModel | None, V, tau, flow, expected: Term, basis=(), varying=(),
                   name_terms: bool = True) -> LyapunovResult:
    """Vdot along the closed loop, Vdot - expected, and both named by the basis terms.

    model None: no mechanical part, the flow is the whole closed loop.  The arithmetic is exact,
    in sparse polynomials (PolyContext) with the trigonometric normal form of the model's ring."""
    V = sp.sympify(V)
    varying = frozenset(varying) | (model.varying if model is not None else frozenset())
    bad = sorted(map(str, V.free_symbols & varying))
    if bad:
        raise CertificateError(f"V depends on {', '.join(bad)}, which vary in time without a known derivative")
    full = {**(model.flow if model is not None else {}), **flow}
    trig = model.ring if model is not None else TrigRing.of(())
    mech = (model.H, model.C, model.G, model.D, model.qd, model.qdd) if model is not None else ()
    ctx = PolyContext(_symbols(V, tau, full, expected, list(basis), *mech), trig)
    F = {k: ctx(v) for k, v in full.items()}
    raw = ctx.ddt(ctx(V), F)
    den = sp.S.One
    if model is None:
        Vdot = ctx.reduce(raw)
    else:
        qdd = [ctx.gen[x] for x in model.qdd]
        a = [raw.diff(x) for x in qdd]
        if any(ai.diff(x) for ai in a for x in qdd):
            raise CertificateError("Vdot is not affine in the accelerations")
        b = raw - sum((ai * x for ai, x in zip(a, qdd)), ctx.R.zero)
        f = [ctx(e) for e in sp.Matrix(tau) - (model.C + model.D) * model.qd - model.G]
        adj = [[ctx(e) for e in row] for row in model.H.adjugate().tolist()]
        det = ctx.reduce(ctx(model.H.det(method="berkowitz")))

        def solve(rhs):
            out = []
            for row in adj:
                num = ctx.reduce(sum((x * y for x, y in zip(row, rhs)), ctx.R.zero))
                q_, r_ = num.div(det)
                if r_:
                    return None
                out.append(q_)
            return out

        if not any(a):
            Vdot = ctx.reduce(b)
        elif (w := solve(a)) is not None:
            Vdot = ctx.reduce(sum((wi * fi for wi, fi in zip(w, f)), b))
        elif (g := solve(f)) is not None:
            Vdot = ctx.reduce(sum((ai * gi for ai, gi in zip(a, g)), b))
        else:
            af = sum((a[i] * adj[i][j] * f[j] for i in range(len(a)) for j in range(len(f))), ctx.R.zero)
            Vdot = ctx.reduce(af + det * b)
            den = model.H.det(method="berkowitz")
    residual = ctx.reduce(Vdot - ctx(sp.expand(den * expected.expr)) if den != 1 else Vdot - ctx(expected.expr))
    holds = not residual
    vn = rn = None
    if name_terms and den == 1:
        def to_poly(e):
            return ctx.reduce(ctx(e))
        rn = Term() if holds else express(residual, list(basis), to_poly)
        parts = [Term((part,)) for part in expected.parts]
        vn = expected if holds else express(Vdot, [*parts, *basis], to_poly)
        if vn is None and rn is not None:
            vn = expected + rn
    return LyapunovResult(ctx, Vdot, residual, den, holds, vn, rn)


@dataclass(frozen=True)
class Certificate:
    """The outcome of one certificate, everything as data (record() -> JSON)."""

    name: str
    title: str
    kind: str                   # "certificate" | "paper" | "broken" | "limit"
    paper: str                  # equations of the paper it is about
    controller: str             # rrarm controller type it certifies ("" for none)
    formulation: str
    V: str
    Vdot: str                   # the derived Vdot, named
    expected: str
    holds: bool                 # Vdot == expected identically (on the abstract model, lemmas used)
    residual: str               # Vdot - expected, named ("0" when it holds)
    residual_raw: str           # the residual in the model's symbols, when it could not be named
    holds_when: tuple           # Condition: under these the residual vanishes identically
    conditions: tuple           # Condition: the proof obligations
    lemmas: tuple               # Lemma: the properties the proof used (all must hold)
    failed_properties: tuple    # Lemma: properties that do not hold, hence were not available
    proves: str
    holds_explicit: bool | None = None   # the same identity on the explicit derived matrices
    notes: str = ""

    @property
    def refused_by(self) -> list[str]:
        """Why the certificate is refused (empty: accepted, possibly under its holds_when)."""
        out = []
        if not self.holds and not self.holds_when:
            out.append(f"Vdot - expected = {self.residual}")
        out += [f"lemma {lem.name} fails" for lem in self.lemmas if not lem.holds]
        out += [f"{c.subject} {c.requirement}: refuted" for c in (*self.conditions, *self.holds_when)
                if c.status == "refuted"]
        if self.holds_explicit is False and self.holds:
            out.append("the explicit check disagrees with the abstract one")
        return out

    @property
    def accepted(self) -> bool:
        return not self.refused_by

    def record(self) -> dict:
        return {
            "name": self.name, "title": self.title, "kind": self.kind, "paper": self.paper,
            "controller": self.controller, "formulation": self.formulation,
            "V": self.V, "Vdot": self.Vdot, "expected": self.expected, "holds": self.holds,
            "holds_explicit": self.holds_explicit, "residual": self.residual,
            "residual_raw": self.residual_raw,
            "holds_when": [c.record() for c in self.holds_when],
            "conditions": [c.record() for c in self.conditions],
            "lemmas": [lem.record() for lem in self.lemmas],
            "failed_properties": [lem.record() for lem in self.failed_properties],
            "accepted": self.accepted, "refused_by": self.refused_by,
            "proves": self.proves, "notes": self.notes,
        }
