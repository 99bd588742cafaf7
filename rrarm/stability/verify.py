"""The certificates applied to a scenario: for each controller, the Lyapunov certificate of
certificates.json with every condition evaluated on the scenario's numbers (gains, the plant's
parameters in every phase between payload events, the controller's model), and for the hybrid
PID + MRAC and the linear-plant MRAC the hyperstability conditions (paper VII.A, eq. 26).

    checks = verify_scenario(rrarm.load_scenario("scenarios/pd.yaml"))
    all(c.ok for c in checks)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rrarm.stability.certificate_registry import CERTIFICATES, CertificateEntry, lemma_conditions
from rrarm.stability.certificates import (NUMERIC_ERRORS, CertificateCheck, ConditionCheck, NotCheckable, _fmt,
                                         evaluate, load_certificates, requirement_met)  # noqa: F401
from rrarm.stability.hyperstability import _is_table_ii, _pid_of


# -- the scenario side --------------------------------------------------------------------------
@dataclass
class Setting:
    """What a controller's conditions are evaluated with."""

    scenario: object
    label: str
    controller: object
    plant: object
    phases: list                       # [(text, {parameter: value})] of the arm plant, or []
    reference_model: object | None = None
    notes: list = field(default_factory=list)
    whole: object = None               # the scenario's controller (a Sum for the hybrid)
    type: str = ""                     # its scenario `type:`


def _parameters(robot, p) -> dict:
    """{name: value} of a parameter vector of the robot."""
    return dict(zip(robot.parameter_names, map(float, p)))


def _phases(scenario, plant):
    """The arm plant's true parameters between payload events, by the robot's parameter names."""
    robot = getattr(plant, "robot", None)
    if robot is None:
        return []
    p = plant.parameter_vector()
    out = [("t >= 0", _parameters(robot, p))]
    for ev in sorted(scenario.events, key=lambda e: e.time):
        p = plant.payload_vector(p, ev.mass)
        out.append((f"after {ev.time:g} s ({ev.mass:g} kg payload)", _parameters(robot, p)))
    return out


def _model_parameters(model) -> dict:
    """A controller's belief (a Robot or ArmParameters) by parameter name."""
    if hasattr(model, "parameters") and not callable(model.parameters):
        return dict(model.parameters)
    return {k: float(getattr(model, k)) for k in model.names()}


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
    robot = getattr(setting.plant, "robot", None)
    n = robot.n if robot is not None else getattr(setting.plant, "n", 2)
    d = [params.get(f"d{i + 1}", 0.0) for i in range(n)] if params is not None else [0.0] * n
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
    """The condition's rows; one row "not checkable" (not met) when its numbers overflow."""
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            return _evaluate_condition_rows(rec, setting, source)
    except NUMERIC_ERRORS as exc:
        kind = next(k for k in ("matrix", "gain", "model", "trajectory") if k in rec)
        return [ConditionCheck(rec[kind], rec["requirement"], rec["why"], f"not checkable: {exc}", False, source)]


def _evaluate_condition_rows(rec: dict, setting: Setting, source="certificate") -> list[ConditionCheck]:
    kind = next(k for k in ("matrix", "gain", "model", "trajectory") if k in rec)
    subject, req, why = rec[kind], rec["requirement"], rec["why"]

    def check(met, value):
        return ConditionCheck(subject, req, why, value, met, source)

    c = setting.controller
    if kind == "trajectory":
        if req == "bounded":
            return [_bounded(setting, check)]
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
        robot = getattr(setting.plant, "robot", None)
        # rr: the certificate's expressions (theta of eq. 22 and d); another robot: all its parameters.
        attrs = rec["parameters"] if robot is None or robot.name == "rr" else list(robot.parameter_names)
        for text, params in plant_phases:
            mine, true = _model_parameters(model), params
            bad = [p for p in attrs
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
            bound = evaluate(rec["bound"], params or setting.phases[0][1])
        met, value = requirement_met(req, M, bound)
        if subject == "A_e" and met:
            from rrarm.control.lyapunov import lyapunov_P
            try:
                lam = np.linalg.eigvalsh(lyapunov_P(M))
                if not np.all(np.isfinite(lam)):
                    raise NotCheckable("eigenvalues of P not finite")
                value += f"; V = x^T P x, A_e^T P + P A_e = -I, eig P in [{_fmt(lam.min())}, {_fmt(lam.max())}]"
            except (ValueError, *NUMERIC_ERRORS) as exc:
                met, value = False, f"{value}; P of A_e^T P + P A_e = -I not checkable: {exc}"
        out.append(check(met, f"{text}: {value}" if text and len(phases) > 1 else value))
    return out


def _bounded(setting: Setting, check) -> ConditionCheck:
    """The desired trajectory bounded: what the reference's entry declares (rrarm.sim.registry
    Bound), evaluated on its numbers -- an undeclared bound is not certified; through a reference
    model W_m (the command r bounded) also W_m Hurwitz."""
    from rrarm.sim.registry import references
    entry = references()[setting.scenario.reference.type]
    if entry.bounded is None:
        return check(False, f"the {entry.name} reference declares no bound on its signals: not certified")
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            bounds = entry.bounds(setting.scenario.build_reference())
    except (ValueError, KeyError, ArithmeticError) as exc:
        return check(False, f"the {entry.name} reference's bound {entry.bounded.expression!r} is not evaluable: {exc}")
    finite = all(np.all(np.isfinite(b)) for b in bounds.values())
    text = f"{entry.name}: " + ", ".join(f"|{k}| <= {_fmt_bound(b)}" for k, b in bounds.items())
    rm = setting.reference_model
    if rm is None:
        return check(finite, text if finite else f"{text}: not finite")
    met, value = requirement_met("Hurwitz", np.array([[0.0, 1.0], [-rm.a_m0, -rm.a_m1]]))
    return check(met and finite, f"reference model W_m Hurwitz ({value}), command {text}")


def _fmt_bound(b) -> str:
    b = np.atleast_1d(b)
    return _fmt(float(b[0])) if b.size == 1 else "(" + ", ".join(_fmt(float(x)) for x in b) + ")"


def _linear_condition(rec, setting, source) -> ConditionCheck:
    from rrarm.control.lyapunov import lyapunov_P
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


# -- which certificate for which controller ------------------------------------------------------------
def _from_certificate(entry: CertificateEntry, setting: Setting, extra=()) -> CertificateCheck:
    name, rec = entry.name, entry.record_of()
    robot = getattr(setting.plant, "robot", None)
    conds = lemma_conditions(entry, robot, setting.controller)
    for r in rec["conditions"]:
        conds += _evaluate_condition(r, setting)
    if not rec["holds"]:
        for r in rec["holds_when"]:
            conds += _evaluate_condition(r, setting, source="holds_when")
    conds += list(extra)
    conds += _joint_term_rows(rec, setting)
    conds += _loop_rows(setting)
    notes = list(setting.notes)
    if not rec["accepted"]:
        notes.append("refused symbolically: " + "; ".join(rec["refused_by"]))
    return CertificateCheck(setting.label, setting.type, name, rec["title"], V=rec["V"], Vdot=rec["Vdot"], holds=rec["holds"],
                            residual=rec["residual"], conditions=tuple(conds), notes=tuple(notes))


def _loop_rows(setting: Setting) -> list[ConditionCheck]:
    """The proofs are about the continuous closed loop of the law and the robot's model (docs/design.md
    §3): a sampled-data run (simulation.control: a zero-order hold at a rate, delay, noise,
    quantisation, saturation; docs/sampled.md) and a MuJoCo plant (another model of the arm, with its
    own integrator, armature, friction loss, limits and contacts; docs/mujoco.md) are outside them.
    Not certified rather than certified on the wrong premise; the run itself shows what happens."""
    out = []
    control = getattr(setting.scenario.simulation, "control", None)
    if control is not None:
        extras = [f"delay {control.delay_samples} sample(s)" if control.delay_samples else "",
                  "noise" if control.noise is not None else "", "quantisation" if control.quantization else "",
                  "saturation" if control.saturation else ""]
        value = ", ".join(x for x in (f"sampled at {_fmt(control.rate)} Hz", *extras) if x)
        out.append(ConditionCheck("the loop", "continuous in time, exact measurements",
                                  "the Lyapunov argument is for the continuous closed loop", value, False))
    if getattr(setting.plant, "engine", None) == "mujoco":
        out.append(ConditionCheck("the plant", "the robot's model (H, C, G, D of its generated folder)",
                                  "the proof is about the model's dynamics", f"MuJoCo's model {setting.plant.model}",
                                  False))
    return out


def _joint_term_rows(rec: dict, setting: Setting) -> list[ConditionCheck]:
    """A plant with Coulomb friction or offsets F(qd) = Fc tanh(qd / eps) + offset (docs/design.md
    §3, "Joint terms"): the certificate holds when the law has F in its model -- an adaptive law
    with friction (Y_f theta_f includes F exactly, lemma regressor_identity_friction), a law whose
    model = plant condition covers every parameter -- or when F is zero.  Otherwise F is a bounded
    disturbance the proof leaves out: ultimate boundedness at best, not the certified convergence
    (the checker does not credit the Coulomb term's passivity, qd^T Fc tanh(qd / eps) >= 0, to PD)."""
    robot = getattr(setting.plant, "robot", None)
    declared = robot.manifest.get("joint_terms", {}).get("declared", []) if robot is not None else []
    if not ({"coulomb", "offset"} & set(declared)) or not setting.phases:
        return []
    subject, req = "F(qd) = Fc tanh(qd/eps) + offset", "in the law's model, or zero"
    why = "the proof's closed loop has no torque outside H, C, G, D and the law's model"
    if getattr(setting.controller, "friction", False):
        return [ConditionCheck(subject, req, why, "in Y_f theta_f, estimated", True)]
    if any("model" in r for r in rec["conditions"]):
        return [ConditionCheck(subject, req, why, "in the model's dynamics (model = plant, above)", True)]
    out = []
    for text, params in setting.phases:
        fc = max((abs(params.get(f"Fc{i}", 0.0)) for i in range(1, robot.n + 1)), default=0.0)
        off = max((abs(params.get(f"offset{i}", 0.0)) for i in range(1, robot.n + 1)), default=0.0)
        zero = fc == 0 and off == 0
        value = "zero" if zero else (f"max Fc {_fmt(fc)}, max |offset| {_fmt(off)}: a bounded disturbance, "
                                     "ultimate boundedness only")
        out.append(ConditionCheck(subject, req, why, (f"{text}: " if text else "") + value, zero))
    return out


def _checks_for(setting: Setting) -> list[CertificateCheck]:
    """The controller's registry entry (rrarm.control.registry) says which certificate applies; the
    certificate's entry (rrarm.stability.certificate_registry) what it rests on."""
    from rrarm.control import ModelReference
    from rrarm.control.registry import controllers
    c = setting.controller
    if isinstance(c, ModelReference):
        setting.reference_model = c.model
        setting.controller = c = c.inner
    name = setting.type
    cert = controllers()[name].certificate_of(c, setting.scenario.plant_entry)
    if not cert.available:
        return [CertificateCheck(setting.label, name, "", cert.title or f"controller type {name!r}",
                                 available=False, notes=tuple(cert.notes))]
    entry = CERTIFICATES.get(cert.name)
    problem = f"no entry {cert.name!r}" if entry is None else None
    if entry is not None and entry.check is None and entry.record is None:
        try:
            entry.record_of()
        except KeyError as exc:
            problem = str(exc.args[0])
    if problem is not None:
        missing = ConditionCheck("certificate", "registered", "a certificate declares the lemmas it rests on and its "
                                 "record (rrarm.stability.certificate_registry)", problem, False)
        return [CertificateCheck(setting.label, name, cert.name, f"certificate {cert.name!r}", conditions=(missing,))]
    if setting.scenario.events:
        setting.notes.extend(cert.event_notes)
    setting.notes.extend(cert.notes)
    if entry.check is not None:
        return [entry.check(setting)]
    law = cert.law if cert.law is not None else c
    extra = [cond for conditions in entry.conditions for cond in conditions(setting, law)]
    setting.controller = law
    return [_from_certificate(entry, setting, extra)]


def verify_scenario(scenario) -> list[CertificateCheck]:
    """The certificate checks of every controller of a loaded scenario (rrarm.load_scenario)."""
    plant = scenario.build_plant()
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


