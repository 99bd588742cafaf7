"""rrarm-verify [SCENARIO.yaml]: stability certificates of a scenario's controllers.

For each controller of the scenario: the Lyapunov certificate that derive/certificates/ proved
symbolically (read from generated/rr/certificates.json -- the runtime never imports sympy): V, the
derived Vdot, whether the identity Vdot == expected holds exactly, and every condition of the
certificate evaluated with the scenario's numbers (gains, the plant's parameters in every phase
between payload events, the controller's model).  For the hybrid PID + MRAC and the linear-plant
MRAC it adds the hyperstability conditions (paper VII.A, eq. 26): rrarm.stability.positive_real
on the MRAC error block and on the hybrid error model of each joint (rrarm.linear).  Without a
file: every certificate of generated/rr/certificates.json, with its symbolic verdicts.

Exit codes: 0 every certificate holds and every condition is met; 1 not certified (a certificate
is refused, a condition is not met, or there is no certificate for a controller); 2 bad input (a
scenario file that does not load -- rrarm's one-line ScenarioError message -- or a missing or stale
generated/rr/certificates.json).  A failing hyperstability condition of a hybrid scenario is a
failure (exit 1), not a warning: the paper's hybrid claim does not follow for it, so the
scenario is not certified.  rrarm-sim only warns (``verify_warning``).

    checks = verify_scenario(rrarm.load_scenario("scenarios/pd.yaml"))
    all(c.ok for c in checks)
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import json
import math
import sys
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

EXIT_OK, EXIT_NOT_CERTIFIED, EXIT_BAD_INPUT = 0, 1, 2
FILENAME = "certificates.json"
FORMAT = 1
_TOL = 1e-12


class CertificatesUnavailable(RuntimeError):
    """generated/rr/certificates.json is missing, of another format, or stale."""


# -- the certificates as data ---------------------------------------------------------------------
def certificates_path() -> Path:
    from .generated_files import robot_folder
    return robot_folder("rr") / FILENAME


def certificates_hash(root: Path, files: list[str]) -> str:
    """The rule of derive/certificates/emit.py::input_hash: sha256 over (path, contents)."""
    h = hashlib.sha256()
    for name in files:
        h.update(name.encode() + b"\0" + (root / name).read_bytes() + b"\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def load_certificates() -> dict:
    """The document of generated/rr/certificates.json, after rrarm.generated_files.manifest() has
    checked every file of generated/rr/ against its sha256 (certificates.json among them); in a
    source checkout (derive/ beside generated/) it must be fresh: its inputs still hash to its input_hash."""
    from .generated_files import GeneratedCodeError, manifest
    path = certificates_path()
    regenerate = "run `python -m derive.certificates --out generated/rr`"
    try:
        # certificates.json is one of the files manifest.json hashes: a hand edit (turning
        # "K_D + D" into "-K_D - D") must not certify anything.
        manifest("rr")
    except GeneratedCodeError as exc:
        raise CertificatesUnavailable(str(exc)) from None
    except (OSError, ValueError, KeyError) as exc:      # a manifest.json that is not the expected JSON
        raise CertificatesUnavailable(f"{path.parent / 'manifest.json'} is unreadable ({type(exc).__name__}: "
                                      f"{exc}): run `make derive`") from None
    if not path.is_file():
        raise CertificatesUnavailable(f"{path} is missing: {regenerate}")
    doc = json.loads(path.read_text())
    if doc.get("format") != FORMAT:
        raise CertificatesUnavailable(f"{path} has format {doc.get('format')}, expected {FORMAT}: {regenerate}")
    root = path.parent.parent.parent          # generated/rr/certificates.json -> the project root
    if (root / "derive" / "certificates").is_dir():
        files = doc["inputs"]
        missing = [f for f in files if not (root / f).is_file()]
        if missing or certificates_hash(root, files) != doc["input_hash"]:
            raise CertificatesUnavailable(f"{path} is stale (derive/ changed since it was written): {regenerate}")
    return doc


def certificate(name: str) -> dict:
    certs = load_certificates()["certificates"]
    if name not in certs:
        raise KeyError(f"no certificate {name!r} in {certificates_path()}")
    return certs[name]


# -- results ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConditionCheck:
    """One condition with the scenario's numbers: met True / False, or None when it cannot be
    checked before simulating (a trajectory assumption, reported, not counted as a failure)."""

    subject: str
    requirement: str
    why: str
    value: str
    met: bool | None
    source: str = "certificate"        # "certificate" | "holds_when" | "hyperstability" | "runtime"

    @property
    def text(self) -> str:
        return f"{self.subject} {self.requirement}"


@dataclass(frozen=True)
class CertificateCheck:
    """A certificate (or a runtime check) for one controller of a scenario."""

    label: str                         # "controller" or the compare key
    controller: str                    # the controller's type
    certificate: str                   # name in certificates.json ("" when there is none)
    title: str
    V: str = ""
    Vdot: str = ""
    holds: bool | None = None          # the identity Vdot == expected (None: no symbolic identity)
    residual: str = "0"
    conditions: tuple = ()
    notes: tuple = ()
    available: bool = True             # False: no certificate exists for this controller

    @property
    def failures(self) -> list[str]:
        out = []
        if not self.available:
            out.append(f"no certificate for controller type {self.controller!r}")
        needs_when = self.holds is False
        when = [c for c in self.conditions if c.source == "holds_when"]
        if needs_when and not when:
            out.append(f"Vdot - expected = {self.residual}")
        for c in self.conditions:
            if c.met is False:
                if c.source == "holds_when":
                    out.append(f"Vdot has the extra term {self.residual}, and {c.text} is not met ({c.value})")
                else:
                    out.append(f"{c.text}: not met ({c.value})")
        return out

    @property
    def ok(self) -> bool:
        return not self.failures


# -- numbers for the conditions ---------------------------------------------------------------------
_FUNCS = {"sqrt": math.sqrt, "abs": abs}


def evaluate(text: str, names: dict):
    """A small arithmetic evaluator for the records' expressions ("K_D + D", "-lam",
    "g*sqrt((L1*m2 + lc1*m1)**2 + ...)"): names, numbers, + - * / **, sqrt, abs."""
    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return node.value
        if isinstance(node, ast.Name):
            if node.id not in names:
                raise KeyError(node.id)
            return names[node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            a, b = ev(node.left), ev(node.right)
            ops = {ast.Add: lambda: a + b, ast.Sub: lambda: a - b, ast.Mult: lambda: a * b,
                   ast.Div: lambda: a / b, ast.Pow: lambda: a ** b}
            for op, f in ops.items():
                if isinstance(node.op, op):
                    return f()
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS:
            return _FUNCS[node.func.id](*(ev(a) for a in node.args))
        raise ValueError(f"unsupported expression {ast.dump(node)}")
    import re
    text = re.sub(r"\blambda\b", "lam", text)          # a Python keyword; the records' lambda is lam
    return ev(ast.parse(text, mode="eval"))


def _fmt(x) -> str:
    return f"{x:.4g}"


def _eigs_sym(M):
    M = np.atleast_2d(np.asarray(M, float))
    return np.linalg.eigvalsh((M + M.T) / 2)


def requirement_met(requirement: str, M, bound=None) -> tuple[bool, str]:
    """(met, what was found) for a numeric matrix or scalar."""
    M = np.atleast_2d(np.asarray(M, float))
    scale = max(1.0, float(np.abs(M).max())) if M.size else 1.0
    if requirement in ("positive definite", "symmetric positive definite", "positive semidefinite"):
        lam = _eigs_sym(M)
        sym_ok = bool(np.allclose(M, M.T, rtol=0, atol=_TOL * scale))
        if requirement == "positive semidefinite":
            met = lam.min() >= -_TOL * scale
        else:
            met = lam.min() > _TOL * scale
        if requirement == "symmetric positive definite" and not sym_ok:
            return False, "not symmetric"
        return bool(met), f"min eig {_fmt(lam.min())}"
    if requirement == "> 0":
        v = float(M.ravel()[0]) if M.size == 1 else None
        if v is None:
            lam = _eigs_sym(M)
            return bool(lam.min() > 0), f"min eig {_fmt(lam.min())}"
        return v > 0, _fmt(v)
    if requirement == "Hurwitz":
        ev = np.linalg.eigvals(M)
        return bool(np.all(ev.real < 0)), f"max Re eig {_fmt(ev.real.max())}"
    if requirement == "zero":
        return bool(np.all(M == 0)), "0" if np.all(M == 0) else f"max |.| {_fmt(np.abs(M).max())}"
    if requirement == "min eigenvalue >":
        lam = _eigs_sym(M)
        return bool(lam.min() > bound), f"min eig {_fmt(lam.min())} vs bound {_fmt(bound)}"
    raise ValueError(f"unknown requirement {requirement!r}")


# -- the scenario side --------------------------------------------------------------------------
@dataclass
class Setting:
    """What a controller's conditions are evaluated with."""

    scenario: object
    label: str
    controller: object
    plant: object
    phases: list                       # [(text, ArmParameters)] of the arm plant, or []
    reference_model: object | None = None
    notes: list = field(default_factory=list)
    whole: object = None               # the scenario's controller (a Sum for the hybrid)
    type: str = ""                     # its scenario `type:`


def _phases(scenario, plant):
    if not hasattr(plant, "params"):
        return []
    out, params = [("t >= 0", plant.params)], plant.params
    for ev in sorted(scenario.events, key=lambda e: e.time):
        params = params.with_payload(ev.mass)
        out.append((f"after {ev.time:g} s ({ev.mass:g} kg payload)", params))
    return out


def _gain(obj, name):
    value = getattr(obj, name, None)
    return None if value is None else np.atleast_2d(np.asarray(value, float))


def _names(setting: Setting, params=None) -> dict:
    """Matrix names of the records -> numbers, for one plant phase."""
    c = setting.controller
    out = {}
    for attr, key in (("K_D", "K_D"), ("K_P", "K_P"), ("lam", "lam"), ("Gamma", "Gamma")):
        v = _gain(c, attr)
        if v is not None:
            out[key] = v
    n = 2
    d = [params.d1, params.d2] if params is not None else [0.0, 0.0]
    out["D"] = np.diag(d)
    if "K_P" in out and "K_D" in out:
        out["A_e"] = np.block([[np.zeros((n, n)), np.eye(n)], [-out["K_P"], -out["K_D"]]])
    if hasattr(c, "gamma"):
        out["gamma"] = np.atleast_2d(float(c.gamma))
    elif "Gamma" in out and out["Gamma"].size == 1:
        out["gamma"] = out["Gamma"]          # the 1-DOF laws' scalar adaptation gain
    m = getattr(setting.plant, "m", None)
    if m is not None:
        out["m"] = np.atleast_2d(float(m))
    return out


def _evaluate_condition(rec: dict, setting: Setting, source="certificate") -> list[ConditionCheck]:
    kind = next(k for k in ("matrix", "gain", "model", "trajectory") if k in rec)
    subject, req, why = rec[kind], rec["requirement"], rec["why"]

    def check(met, value):
        return ConditionCheck(subject, req, why, value, met, source)

    c = setting.controller
    if kind == "trajectory":
        if req == "bounded":
            rm = setting.reference_model
            if rm is None:
                return [check(True, f"{setting.scenario.reference.type} reference (closed form, bounded)")]
            A = np.array([[0.0, 1.0], [-rm.a_m0, -rm.a_m1]])
            met, value = requirement_met("Hurwitz", A)
            return [check(met, f"reference model W_m Hurwitz ({value}), pulse command bounded")]
        damping = getattr(c, "damping", None)
        if subject == "J(q)" and damping is not None:
            return [check(None, f"assumed: the scenario's path is checked against the singular circles; inside "
                                f"the damping band |sin q2| < {damping.w0:g} the law is not the certified one")]
        return [check(None, "assumed: not checkable before simulating")]
    if kind == "model":
        plant_phases = setting.phases
        model = getattr(c, "model", None)
        attrs = rec["parameters"]
        if all(hasattr(c, a) and hasattr(setting.plant, a) for a in attrs):
            # beliefs about the environment (k_e, wall_x): the controller's against the plant's
            bad = [a for a in attrs if not math.isclose(float(getattr(c, a)), float(getattr(setting.plant, a)),
                                                        rel_tol=1e-12, abs_tol=1e-15)]
            text = ", ".join(f"{a} = {_fmt(float(getattr(c, a)))}" for a in attrs)
            return [check(not bad, f"{text} (controller = plant)" if not bad else
                          "differ: " + ", ".join(f"{a} {_fmt(float(getattr(c, a)))} vs plant "
                                                 f"{_fmt(float(getattr(setting.plant, a)))}" for a in bad))]
        if model is None or not plant_phases:
            return [check(False, "no controller model to compare")]
        out = []
        for text, params in plant_phases:
            mine = {k: getattr(model, k) for k in model.names()}
            true = {k: getattr(params, k) for k in params.names()}
            bad = [p for p in rec["parameters"]
                   if not math.isclose(evaluate(p, mine), evaluate(p, true), rel_tol=1e-12, abs_tol=1e-15)]
            out.append(check(not bad, f"{text}: " + ("model = plant" if not bad else f"differ in {', '.join(bad)}")))
        return out
    # matrices and gains, per plant phase when they involve D
    if subject in ("H", "M_x"):
        return [check(True, "physical arm (m, L, lc > 0): kinetic energy > 0")]
    if subject == "u_pid":
        pid = _pid_of(setting.whole)
        gains = [] if pid is None else [g for b in pid.blocks.values() for g in (b.Kp, b.Ki, b.Kd)]
        zero = not any(gains)
        table = " (Table II)" if pid is not None and _is_table_ii(pid) else ""
        return [check(zero, f"PID torque present{table}" if not zero else "no PID torque")]
    if subject in ("P", "Q", "b"):
        return [_linear_condition(rec, setting, source)]
    # Per plant phase (a payload changes the arm) when the matrix involves D or the bound
    # depends on the arm's parameters.
    per_phase = "D" in subject.split() or "bound" in rec
    phases = setting.phases if (per_phase and setting.phases) else [("", None)]
    if not setting.phases:
        phases = [("", None)]
    out = []
    for text, params in phases:
        names = _names(setting, params)
        try:
            M = evaluate(subject, names)
        except KeyError as exc:
            out.append(check(False, f"the controller has no {exc.args[0]}"))
            continue
        bound = None
        if "bound" in rec:
            true = {k: getattr(params or setting.phases[0][1], k) for k in (params or setting.phases[0][1]).names()}
            bound = evaluate(rec["bound"], true)
        met, value = requirement_met(req, M, bound)
        if subject == "A_e" and met:
            from .linear import lyapunov_P
            P = lyapunov_P(M)
            lam = np.linalg.eigvalsh(P)
            value += f"; V = x^T P x, A_e^T P + P A_e = -I, eig P in [{_fmt(lam.min())}, {_fmt(lam.max())}]"
        out.append(check(met, f"{text}: {value}" if text and len(phases) > 1 else value))
    return out


def _linear_condition(rec, setting, source) -> ConditionCheck:
    from .linear import lyapunov_P
    c = setting.controller
    subject, req, why = rec.get("matrix", rec.get("gain")), rec["requirement"], rec["why"]
    if subject == "b":
        b = getattr(setting.plant, "b", None)
        return ConditionCheck(subject, req, why, "no linear plant" if b is None else _fmt(b),
                              None if b is None else b > 0, source)
    Q = np.asarray(getattr(c, "Q", np.eye(2)), float)
    A = np.array([[0.0, 1.0], [-c.a_m0, -c.a_m1]])
    if subject == "Q":
        met, value = requirement_met(req, Q)
        return ConditionCheck(subject, req, why, value, met, source)
    try:
        P = lyapunov_P(A, Q)
    except ValueError as exc:
        return ConditionCheck(subject, req, why, str(exc), False, source)
    met, value = requirement_met(req, P)
    return ConditionCheck(subject, req, why, value + f" (P of A_m^T P + P A_m = -Q)", met, source)


def _pid_of(controller):
    from .controllers import PID, ModelReference, Sum
    if isinstance(controller, ModelReference):
        controller = controller.inner
    if isinstance(controller, PID):
        return controller
    if isinstance(controller, Sum):
        for part in controller.parts:
            if isinstance(part, PID):
                return part
    return None


# -- hyperstability (paper VII) ---------------------------------------------------------------------
def _pr_text(r) -> str:
    return f"PR {'yes' if r.is_pr else 'no'}, SPR {'yes' if r.is_spr else 'no'}: {r.reason}"


def hyperstability_conditions(setting: Setting, Q=None, with_pid=True) -> list[ConditionCheck]:
    """positive_real on the MRAC error block (SPR) and, with the PID, on the hybrid error model of
    each joint: PR is the paper's eq. 26 (hyperstability), SPR what makes eps -> 0."""
    import control

    from .linear import JointPID, hybrid_error_model, lyapunov_P
    from .stability import positive_real
    rm = setting.reference_model
    a_m1, a_m0 = (rm.a_m1, rm.a_m0) if rm is not None else (8.0, 25.0)
    Qm = np.eye(2) if Q is None else np.asarray(Q, float)
    q_text = "Q = I" if Q is None or np.allclose(Qm, np.eye(2)) else f"Q = {Qm.tolist()}"
    out = []
    A_m = np.array([[0.0, 1.0], [-a_m0, -a_m1]])
    b = np.array([[0.0], [1.0]])
    try:
        P = lyapunov_P(A_m, Qm)
        r = positive_real(control.ss(A_m, b, b.T @ P, 0.0))
        out.append(ConditionCheck(f"MRAC error block b^T P (sI - A_m)^-1 b ({q_text})", "strictly positive real",
                                  "hyperstability of the adaptive loop with eps -> 0 (paper VII.A)",
                                  _pr_text(r), r.is_spr, "hyperstability"))
    except ValueError as exc:
        out.append(ConditionCheck("MRAC error block", "strictly positive real", "", str(exc), False, "hyperstability"))
    pid = _pid_of(setting.whole) if with_pid else None
    if pid is None:
        return out
    why_pr = "eq. 26: Z(s) positive real <=> the hybrid loop's linear block is hyperstable"
    why_spr = "strictly positive real: what the adaptive law needs for eps -> 0 (convergence)"
    for j in (1, 2):
        subject = f"hybrid error model, joint {j} (Table II{'' if _is_table_ii(pid) else ' replaced'}, {q_text})"
        if not (math.isclose(a_m1, 8.0) and math.isclose(a_m0, 25.0)):
            for req, why in (("positive real", why_pr), ("strictly positive real", why_spr)):
                out.append(ConditionCheck(subject, req, why, "hybrid_error_model is built for W_m of eq. 24 "
                                          f"(8, 25); the scenario has ({a_m1:g}, {a_m0:g}): not checked",
                                          False, "hyperstability"))
            continue
        joint = JointPID(position=pid.blocks[f"q{j}"], velocity=pid.blocks[f"qd{j}"])
        r = positive_real(hybrid_error_model(joint, Qm))
        out.append(ConditionCheck(subject, "positive real", why_pr, _pr_text(r), r.is_pr, "hyperstability"))
        out.append(ConditionCheck(subject, "strictly positive real", why_spr, _pr_text(r), r.is_spr,
                                  "hyperstability"))
    return out


def _is_table_ii(pid) -> bool:
    from .controllers import TABLE_II
    return all(pid.blocks[k] == TABLE_II[k] for k in TABLE_II)


def _linear_pid_loop(setting: Setting) -> CertificateCheck:
    """PID alone on the linear plant: the closed loop 1 - K(s) G_p(s) = 0 per joint, Hurwitz."""
    import control
    pid, plant = _pid_of(setting.controller), setting.plant
    conds = []
    s = control.tf("s")
    Gp = plant.b / (s**2 + plant.a1 * s + plant.a0)
    for j in (1, 2):
        # s * Ki/s of the velocity block is the constant Ki: cancel it (as rrarm.linear does).
        K = control.minreal(pid.blocks[f"q{j}"].tf() + s * pid.blocks[f"qd{j}"].tf(), verbose=False)
        loop = control.minreal(control.feedback(Gp * K, 1, sign=1), verbose=False)
        poles = loop.poles()
        met = bool(np.all(poles.real < 0))
        conds.append(ConditionCheck(f"joint {j}: 1 - K(s) G_p(s) = 0", "Hurwitz",
                                    "the linear loop is exponentially stable (bounded error for bounded r)",
                                    f"max Re pole {_fmt(poles.real.max())}", met, "runtime"))
    return CertificateCheck(setting.label, setting.type, "", "PID on the linear plant: closed-loop poles",
                            V="x^T P x (A^T P + P A = -I exists iff Hurwitz)", Vdot="-x^T x", holds=None,
                            conditions=tuple(conds), notes=("numeric check of the linear loop (eq. 25 + eq. 27)",))


# -- which certificate for which controller ------------------------------------------------------------
def _from_certificate(name: str, setting: Setting, extra=()) -> CertificateCheck:
    rec = certificate(name)
    conds = []
    for r in rec["conditions"]:
        conds += _evaluate_condition(r, setting)
    if not rec["holds"]:
        for r in rec["holds_when"]:
            conds += _evaluate_condition(r, setting, source="holds_when")
    conds += list(extra)
    notes = list(setting.notes)
    if not rec["accepted"]:
        notes.append("refused symbolically: " + "; ".join(rec["refused_by"]))
    return CertificateCheck(setting.label, setting.type, name, rec["title"], V=rec["V"], Vdot=rec["Vdot"], holds=rec["holds"],
                            residual=rec["residual"], conditions=tuple(conds), notes=tuple(notes))


def _checks_for(setting: Setting) -> list[CertificateCheck]:
    from .controllers import PD, PID, ComputedTorque, LinearMRAC, ModelReference, SlotineLi, Sum
    c = setting.controller
    if isinstance(c, ModelReference):
        setting.reference_model = c.model
        setting.controller = c = c.inner
    if isinstance(c, PD):
        return [_from_certificate("pd_gravity_compensated" if c.gravity_compensation else "pd_uncompensated",
                                  setting)]
    if isinstance(c, ComputedTorque):
        return [_from_certificate("computed_torque", setting)]
    if isinstance(c, SlotineLi):
        if setting.scenario.events:
            setting.notes.append("theta changes at the payload events: the certificate applies on each "
                                 "interval between them (theta piecewise constant)")
        return [_from_certificate("adaptive_joint_space" if c.friction else "adaptive_joint_space_no_friction",
                                  setting)]
    if isinstance(c, LinearMRAC):
        return [_from_certificate("linear_mrac", setting, hyperstability_conditions(setting, c.Q, with_pid=False))]
    if isinstance(c, Sum):
        law = next((p for p in c.parts if not isinstance(p, PID)), None)
        hyper = hyperstability_conditions(setting, getattr(law, "Q", None))
        setting.controller = law
        name = "hybrid_linear_mrac_pid" if isinstance(law, LinearMRAC) else "hybrid_adaptive_pid"
        return [_from_certificate(name, setting, hyper)]
    if isinstance(c, PID):
        if getattr(setting.plant, "kind", None) == "linear":
            return [_linear_pid_loop(setting)]
        return [CertificateCheck(setting.label, setting.type, "", "PID on the nonlinear arm", available=False,
                                 notes=("the paper gives no Lyapunov certificate for PID on the arm; "
                                        "local stability by linearization is not checked",))]
    kind = type(c).__name__
    if kind == "OperationalSpace":
        return [_from_certificate("adaptive_operational_space", setting)]
    if kind == "ForceControl":
        name = ("adaptive_force_wall" if c.wall_x is not None else
                "adaptive_force" if c.k_e is not None else "adaptive_force_unknown_stiffness")
        return [_from_certificate(name, setting)]
    # Controllers added later: a certificate whose `controller` is their type.
    name = getattr(c, "name", type(c).__name__)
    doc = load_certificates()["certificates"]
    match = [k for k in load_certificates()["order"] if doc[k]["controller"] == name and doc[k]["kind"] == "certificate"]
    if match:
        return [_from_certificate(match[0], setting)]
    return [CertificateCheck(setting.label, setting.type or name, "", f"controller type {name!r}", available=False)]


def verify_scenario(scenario) -> list[CertificateCheck]:
    """The certificate checks of every controller of a loaded scenario (rrarm.load_scenario)."""
    plant = scenario.plant.build()
    phases = _phases(scenario, plant)
    specs = scenario.controllers_spec()
    out = []
    for label, controller in scenario.build_controllers().items():
        out += _checks_for(Setting(scenario, label, controller, plant, phases, whole=controller,
                                   type=specs[label].type))
    return out


def verify_warning(scenario) -> str | None:
    """One line for rrarm-sim when the scenario is not certified (None when it is); never raises.
    A failing hyperstability condition is named first (it is the paper's claim for the hybrid)."""
    try:
        checks = verify_scenario(scenario)
    except Exception as exc:          # a warning path: report, never stop the simulation
        return f"stability certificates not checked: {exc}"
    failures = []
    for c in checks:
        who = ": ".join(x for x in (c.label if c.label != "controller" else "", c.certificate) if x)
        for f in c.failures:
            rank = 2 - ("positive real: not met" in f) - ("strictly positive real" not in f and "positive real" in f)
            failures.append((rank, f"{who}: {f}" if who else f))
    if not failures:
        return None
    failures.sort(key=lambda x: x[0])
    more = f" (+{len(failures) - 1} more)" if len(failures) > 1 else ""
    return f"stability not certified: {failures[0][1]}{more}; see rrarm-verify"


# -- the table ---------------------------------------------------------------------------------------
def _yes(v) -> str:
    return {True: "yes", False: "no", None: "-"}[v]


def _console():
    import os

    from rich.console import Console
    width = None if sys.stdout.isatty() else int(os.environ.get("COLUMNS", 200))
    return Console(width=width, highlight=False, markup=False)


def _row(table, *cells):
    """Cells as plain Text: the records contain brackets that rich would read as markup."""
    from rich.text import Text
    table.add_row(*(Text(str(c)) for c in cells))


def render_scenario(checks, title: str, console=None) -> None:
    from rich.table import Table
    console = console or _console()
    table = Table(title=title, show_lines=True)
    for col in ("controller", "certificate", "V", "Vdot (derived)", "identity", "condition", "scenario value", "met"):
        table.add_column(col, overflow="fold")
    for c in checks:
        first = True
        rows = c.conditions or (None,)
        for cond in rows:
            head = [c.label if c.label != "controller" else c.controller,
                    (c.certificate or "none") + ("" if not first else f"\n{c.title}"), c.V, c.Vdot,
                    _yes(c.holds) if c.available else "-"] if first else ["", "", "", "", ""]
            if cond is None:
                tail = ["", "; ".join(c.notes), "no" if not c.ok else "yes"]
            else:
                label = cond.text if cond.source != "holds_when" else f"(residual vanishes if) {cond.text}"
                tail = [label, cond.value, {True: "yes", False: "NO", None: "assumed"}[cond.met]]
            _row(table, *head, *tail)
            first = False
    console.print(table)
    for c in checks:
        for note in c.notes:
            console.print(f"note: {c.label}: {note}")
    bad = [c for c in checks if not c.ok]
    for c in bad:
        for f in c.failures:
            console.print(f"not certified: {c.label if c.label != 'controller' else c.controller}: "
                          f"{c.certificate or c.controller}: {f}")
    console.print("certified" if not bad else "NOT certified")


def render_all(doc: dict, console=None) -> bool:
    """Every certificate with its symbolic verdict; True when each 'certificate' is accepted and
    each 'broken' variant refused."""
    from rich.table import Table
    console = console or _console()
    table = Table(title=f"stability certificates ({certificates_path()})", show_lines=True)
    for col in ("certificate", "kind", "paper", "V", "Vdot (derived)", "identity", "conditions", "verdict"):
        table.add_column(col, overflow="fold")
    good = True
    for name in doc["order"]:
        rec = doc["certificates"][name]
        conds = [_short(r) + ("" if r["symbolic"] == "open" else f" ({r['symbolic']})") for r in rec["conditions"]]
        if not rec["holds"]:
            conds = [f"residual: {rec['residual']}"] + [f"vanishes if {_short(r)}" for r in rec["holds_when"]] + conds
        verdict = "accepted" if rec["accepted"] else "refused"
        if rec["kind"] == "broken":
            verdict += " (as it must)" if not rec["accepted"] else " (BROKEN VARIANT ACCEPTED)"
        if not rec["accepted"]:
            verdict += ": " + "; ".join(rec["refused_by"])
        elif rec["holds_when"]:
            verdict += " only if " + ", ".join(_short(r) for r in rec["holds_when"])
        if (rec["kind"] == "certificate" and not rec["accepted"]) or (rec["kind"] == "broken" and rec["accepted"]):
            good = False
        _row(table, name, rec["kind"], rec["paper"], rec["V"], rec["Vdot"],
                      f"{_yes(rec['holds'])}" + ("" if rec["holds_explicit"] is None
                                                 else f" (explicit: {_yes(rec['holds_explicit'])})"),
                      "\n".join(conds), verdict)
    console.print(table)
    console.print("all certificates hold and every broken variant is refused" if good else
                  "UNEXPECTED: a certificate is refused or a broken variant accepted")
    return good


def _short(rec: dict) -> str:
    """A condition record in a few characters: 'K_D + D > 0', 'Gamma = Gamma^T > 0', ..."""
    x, req = _subject(rec), rec["requirement"]
    table = {"positive definite": f"{x} > 0", "symmetric positive definite": f"{x} = {x}^T > 0",
             "positive semidefinite": f"{x} >= 0", "> 0": f"{x} > 0", "zero": f"{x} = 0",
             "equal": f"{x} = plant's", "min eigenvalue >": f"min eig {x} > {rec.get('bound', 'bound')}"}
    return table.get(req, f"{x} {req}")


def _subject(rec: dict) -> str:
    return next(rec[k] for k in ("matrix", "gain", "model", "trajectory") if k in rec)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="rrarm-verify", description="Stability certificates of a scenario "
                                 "(or, without a file, all certificates).")
    ap.add_argument("scenario", nargs="?", type=Path, help="scenario YAML file")
    args = ap.parse_args(argv)
    from .scenario import ScenarioError, load_scenario
    try:
        doc = load_certificates()
        if args.scenario is None:
            return EXIT_OK if render_all(doc) else EXIT_NOT_CERTIFIED
        scenario = load_scenario(args.scenario)
        checks = verify_scenario(scenario)
    except (ScenarioError, CertificatesUnavailable) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    render_scenario(checks, f"stability certificates: {args.scenario} ({scenario.name})")
    return EXIT_OK if all(c.ok for c in checks) else EXIT_NOT_CERTIFIED


if __name__ == "__main__":
    raise SystemExit(main())
