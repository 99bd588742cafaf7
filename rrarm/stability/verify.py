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

from rrarm.stability.certificates import (CertificateCheck, ConditionCheck, _fmt, certificate, evaluate,
                                         lemma_conditions, load_certificates, requirement_met)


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
            from rrarm.stability.linear import lyapunov_P
            P = lyapunov_P(M)
            lam = np.linalg.eigvalsh(P)
            value += f"; V = x^T P x, A_e^T P + P A_e = -I, eig P in [{_fmt(lam.min())}, {_fmt(lam.max())}]"
        out.append(check(met, f"{text}: {value}" if text and len(phases) > 1 else value))
    return out


def _linear_condition(rec, setting, source) -> ConditionCheck:
    from rrarm.stability.linear import lyapunov_P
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
    from rrarm.control import PID, ModelReference, Sum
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

    from rrarm.stability.linear import JointPID, hybrid_error_model, lyapunov_P
    from rrarm.stability import positive_real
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
    from rrarm.control import TABLE_II
    return all(pid.blocks[k] == TABLE_II[k] for k in TABLE_II)


def _linear_pid_loop(setting: Setting) -> CertificateCheck:
    """PID alone on the linear plant: the closed loop 1 - K(s) G_p(s) = 0 per joint, Hurwitz."""
    import control
    pid, plant = _pid_of(setting.controller), setting.plant
    conds = []
    s = control.tf("s")
    Gp = plant.b / (s**2 + plant.a1 * s + plant.a0)
    for j in (1, 2):
        # s * Ki/s of the velocity block is the constant Ki: cancel it (as rrarm.stability.linear does).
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
    robot = getattr(setting.plant, "robot", None)
    conds = lemma_conditions(name, robot, getattr(setting.controller, "friction", False))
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
    from rrarm.control import PD, PID, ComputedTorque, LinearMRAC, ModelReference, SlotineLi, Sum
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


