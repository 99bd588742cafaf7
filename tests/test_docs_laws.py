"""The law each controller's docstring states is the law it runs.  Every controller module of
rrarm/control/ writes its law once, as a law block in its docstring (tests/law_blocks.py reads and
evaluates them; docs/design.md §3 gives the notation and carries the same blocks).  Here, for every
registered controller -- its registry examples on rr and planar3, other gains, and every controller of
every scenario file, spatial robots included -- the block evaluated at seeded random states equals the
certified NumPy law (tests/certified_laws.py) and the compiled law (the controller's CasADi law in a
Function), and at samples of a short run it equals the torque the compiled closed loop applied.  A
docstring changed to a wrong rule (J^-T for J^-1 in the pose law, computed torque without D qd, ...)
fails; every block applies to some controller; docs/design.md holds exactly the docstrings' blocks."""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import certified_laws
import law_blocks as L
import rrarm
from rrarm.control.registry import controllers
from rrarm.scenario.runner import run_scenario
from rrarm.scenario.schema import parse_scenario
from rrarm.sim.registry import plants, references

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = {"rr": 2, "planar3": 3}
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.yaml") if not p.name.startswith("sweep_"))
BLOCKS = L.documented_blocks()


def certified_law(c):
    """The certified NumPy law of a built controller (the adapter to where it lives)."""
    return lambda *args: certified_laws.certified(c, *args)


# -- the controllers: registry examples, other gains, scenario files ---------------------------------------
def example_scenario(robot: str, ctype: str, spec: dict, plant: str):
    n, entry, p = ROBOTS[robot], controllers()[ctype], plants()[plant]
    ref = next(k for k, e in references().items() if entry.tracks(e))
    return parse_scenario({"name": "c", "robot": robot, "plant": {"type": p.types[0], **p.example(n)},
                           "reference": {"type": ref, **references()[ref].example(n, p)},
                           "controller": {"type": ctype, **spec}, "simulation": {"t_final": 0.1}})


OTHER_GAINS = [  # besides the examples: full matrices, a belief with friction, other W_m and PID gains
    ("pd", {"K_P": [[40.0, 3.0], [3.0, 30.0]], "K_D": [5.0, 7.0], "gravity_compensation": True,
            "model": {"m1": 12.0}}, "arm"),
    ("computed_torque", {"K_P": [30.0, 40.0], "K_D": [[9.0, 1.0], [1.0, 8.0]], "model": {"m2": 3.0, "d1": 0.4,
                                                                                          "d2": 0.7}}, "arm"),
    ("adaptive", {"friction": True, "K_D": [[20.0, 2.0], [2.0, 30.0]], "lam": [3.0, 4.0], "Gamma": 2.5}, "arm"),
    ("mrac", {"linear": {"gamma": 3.0, "Q": [[2.0, 0.5], [0.5, 1.0]]},
              "reference_model": {"a_m1": 6.0, "a_m0": 13.0, "b_m": 2.0}}, "linear"),
    ("hybrid", {"reference_model": {"a_m1": 6.0, "a_m0": 13.0, "b_m": 2.0},
                "gains": {"q1": {"Kp": -20.0, "Ki": -40.0, "Kd": -2.0, "N": 300.0}}}, "arm"),
]


def controller_cases():
    """(id, controller, reference, plant kind, q0 or None) for every case."""
    out = []
    for name, entry in controllers().items():
        for robot, n in ROBOTS.items():
            for plant in (k for k, e in plants().items() if entry.runs_on(e)):
                if plant == "mass_spring" and robot != "rr":
                    continue
                for k, spec in enumerate(entry.examples(n, plants()[plant])):
                    out.append((f"{robot}-{name}{k}-{plant}", example_scenario(robot, name, spec, plant)))
    for k, (name, spec, plant) in enumerate(OTHER_GAINS):
        out.append((f"rr-{name}-gains{k}-{plant}", example_scenario("rr", name, spec, plant)))
    for path in SCENARIOS:
        out.append((path.stem, rrarm.load_scenario(path)))
    cases = []
    for case_id, s in out:
        for label, c in s.build_controllers().items():
            cases.append(pytest.param(c, s, id=case_id if len(s.build_controllers()) == 1 else f"{case_id}-{label}"))
    return cases


CASES = controller_cases()


def draws(c, scenario, count: int, seed: int = 5):
    """Seeded (t, q, qd, xc, numeric signals, extra sensor inputs) near the plant's q0 (task-space laws:
    within reach) or anywhere (joint-space laws)."""
    rng = np.random.default_rng(seed)
    plant, ref = scenario.build_plant(), scenario.build_reference()
    n = plant.n
    q0 = getattr(plant, "q0", None) if getattr(c, "damping", None) is not None else None
    for _ in range(count):
        q = np.asarray(q0, float) + rng.normal(0, 0.15, n) if q0 is not None else rng.normal(size=n)
        t, qd, xc = rng.uniform(0, 8), rng.normal(0, 0.5, n), rng.normal(size=c.n_states)
        sig = {k: np.array(ca.DM(v)).ravel() for k, v in ref.signals(ca.DM(t)).items()}
        extra = {"f_e": np.array([rng.normal()]), "fd_e": np.array([rng.normal()])} \
            if scenario.plant.kind == "mass_spring" else {}
        yield t, q, qd, xc, {**sig, **extra}, extra


def compiled_law(c, scenario, extra_names):
    """The controller's law as the simulator builds it (CasADi SX), in one Function of
    (t, q, qd, xc, sensor inputs)."""
    n = scenario.build_plant().n
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    extra = {k: ca.SX.sym(k) for k in extra_names}
    tau, xc_dot = c.law(t, q, qd, xc, {**scenario.build_reference().signals(t), **extra})
    return ca.Function("law", [t, q, qd, xc, *extra.values()], [tau, xc_dot])


def assert_close(got, want, what: str):
    got, want = np.ravel(got), np.ravel(want)
    scale = max(1.0, float(np.abs(want).max(initial=0.0)))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-10 * scale, err_msg=what)


@pytest.mark.parametrize("c, scenario", CASES)
def test_docstring_law_is_the_certified_and_the_compiled_law(c, scenario):
    f = None
    for t, q, qd, xc, sig, extra in draws(c, scenario, 3):
        doc = L.evaluate(c, t, q, qd, xc, sig, blocks=BLOCKS)
        certified = certified_law(c)(t, q, qd, xc, sig)
        f = f or compiled_law(c, scenario, extra)
        compiled = [np.array(v).ravel() for v in f(t, q, qd, xc, *extra.values())]
        for name, a, b, k in [("tau", doc[0], certified[0], 0), ("xc_dot", doc[1], certified[1], 1)]:
            assert_close(a, b, f"{name}: the docstring's law against the certified law")
            assert_close(a, compiled[k], f"{name}: the docstring's law against the compiled law")


def applied_blocks(c) -> list:
    """The blocks that evaluating c reads: its own, and those of the laws it wraps."""
    out = [L.applicable(c, BLOCKS)]
    for _, sub in L.subcontrollers(c):
        out += applied_blocks(sub)
    if getattr(c, "wall_x", None) is not None:
        out.append(L.applicable(c, BLOCKS, "OperationalSpace"))
    return out


def test_every_block_applies_to_a_controller():
    applied = {(b.cls, b.condition) for p in CASES for b in applied_blocks(p.values[0])}
    unused = [b.fenced().splitlines()[0] for b in BLOCKS if (b.cls, b.condition) not in applied]
    assert unused == [], f"law blocks that no controller uses: {unused}"


def test_every_registered_controller_is_a_case():
    kinds = {spec.type for p in CASES for spec in p.values[1].controllers_spec().values()}
    assert kinds == set(controllers())


# -- the compiled closed loop's own torques -----------------------------------------------------------------
def sample_signals(scenario, result, k: int) -> dict:
    """The reference's signals at sample k (and the mass-spring sensor: f_e = k_e x, eq. 16)."""
    ref = scenario.build_reference()
    sig = {key: np.array(ca.DM(v)).ravel() for key, v in ref.signals(ca.DM(result.t[k])).items()}
    if scenario.plant.kind == "mass_spring":
        k_e = result.p[k, 1]
        sig.update(f_e=np.array([k_e * result.q[k, 0]]), fd_e=np.array([k_e * result.qd[k, 0]]))
    return sig


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_docstring_law_is_the_torque_the_loop_applied(path):
    """At samples of the scenario's regression run (its expect horizon, so the compiled loop is the
    one tests/scenarios compiles), tau of the docstring's law at the logged (t, q, qd, xc) is the
    logged torque.  A sampled-data run's law reads what its sensors gave (q_meas, qd_meas: delayed,
    noisy, quantised) and its torque is held saturated (docs/sampled.md)."""
    scenario = rrarm.load_scenario(path)
    short = scenario.with_horizon(scenario.expect.horizon or scenario.simulation.t_final)
    results = run_scenario(short)
    built = short.build_controllers()
    for label, result in results.items():
        c = built[label]
        q, qd = result.signals.get("q_meas", result.q), result.signals.get("qd_meas", result.qd)
        limit = (result.meta.get("control") or {}).get("saturation")
        for k in np.linspace(0, len(result.t) - 1, 7).astype(int):
            tau, _ = L.evaluate(c, result.t[k], q[k], qd[k], result.xc[k], sample_signals(short, result, k),
                                blocks=BLOCKS)
            if limit is not None:
                tau = np.clip(np.ravel(tau), -np.asarray(limit), np.asarray(limit))
            assert_close(tau, result.tau[k], f"{path.name} [{label}] at t = {result.t[k]:g} s")


# -- a wrong rule in a docstring is caught --------------------------------------------------------------------
def mutated(cls: str, old: str, new: str, condition: str | None = None) -> list:
    """The documented blocks with one text change in the block of `cls` (and condition)."""
    out, changed = [], 0
    for b in BLOCKS:
        if b.cls == cls and b.condition == condition:
            assert old in b.text, f"{old!r} is not in the block of {cls}"
            b = L.LawBlock(b.cls, b.condition, b.text.replace(old, new), b.source)
            changed += 1
        out.append(b)
    assert changed == 1
    return out


SLIPS = {
    # the pose law's adaptation with J^-T (pose.py's docstring before): opspace_puma560 diverges at 0.054 s
    "pose_J^-T": ("OperationalSpace", "Y^T @ J_inv @ s", "Y^T @ J_inv^T @ s", "orientation_d is not None"),
    "computed_torque_without_D_qd": ("ComputedTorque", " + D @ qd", "", None),
    "adaptive_sign": ("SlotineLi", "-Gamma @ Y^T @ s", "Gamma @ Y^T @ s", None),
    "printed_s": ("SlotineLi", "s = edot + lam @ e", "s = edot - lam @ e", None),
    "opspace_J^-1_regressor": ("OperationalSpace", "Y_x = J_inv^T @ Y", "Y_x = J_inv @ Y", None),
    "opspace_no_Jdot": ("OperationalSpace", "(xrdd - Jdot(q, qd) @ qrd)", "xrdd", None),
    "W_m_sign": ("ModelReference", "- a_m0 * y_m", "+ a_m0 * y_m", None),
    "pid_filter": ("PID", "pid_q_filt_dot = N_q * (e - pid_q_filt)", "pid_q_filt_dot = N_q * (pid_q_filt - e)", None),
    "linear_mrac_b": ("LinearMRAC", "Pb = P @ [0, 1]", "Pb = P @ [1, 0]", None),
    "pd_gravity": ("PD", "+ (G(q) if gravity_compensation else 0)", "", None),
    "force_wall_push": ("ForceControl", "(x(q)[0] - wall_x)^+", "(wall_x - x(q)[0])^+", "wall_x is not None"),
    "force_stiffness": ("ForceControl", "x_d = f_d / k_e", "x_d = f_d * k_e", None),
    "hybrid_pid_dropped": ("Sum", "tau = tau_1 + tau_2", "tau = tau_1", None),
}
SLIP_CASES = {"pose_J^-T": "opspace_puma560", "computed_torque_without_D_qd": "rr-computed_torque-gains1-arm",
              "adaptive_sign": "adaptive", "printed_s": "rr-adaptive1-arm", "opspace_J^-1_regressor": "opspace",
              "opspace_no_Jdot": "planar3-opspace0-arm", "W_m_sign": "mrac", "pid_filter": "pid",
              "linear_mrac_b": "rr-mrac-gains3-linear", "pd_gravity": "rr-pd-gains0-arm",
              "force_wall_push": "force_wall", "force_stiffness": "force",
              "hybrid_pid_dropped": "hybrid"}


@pytest.mark.parametrize("slip", SLIPS)
def test_a_wrong_rule_in_a_docstring_is_caught(slip):
    (param,) = [p for p in CASES if p.id == SLIP_CASES[slip]]
    c, scenario = param.values
    blocks = mutated(*SLIPS[slip][:3], condition=SLIPS[slip][3])
    mismatches = 0
    for t, q, qd, xc, sig, _ in draws(c, scenario, 3):
        if scenario.plant.kind == "arm_wall":
            q = np.asarray(scenario.build_plant().q0, float) + 0.02       # the tip beyond the wall: pushed
        certified = certified_law(c)(t, q, qd, xc, sig)
        assert_close(L.evaluate(c, t, q, qd, xc, sig, blocks=BLOCKS)[0], certified[0], "the documented law")
        wrong = L.evaluate(c, t, q, qd, xc, sig, blocks=blocks)
        mismatches += not (np.allclose(wrong[0], certified[0], rtol=1e-6) and
                           np.allclose(wrong[1], certified[1], rtol=1e-6))
    assert mismatches == 3, f"{slip}: the wrong rule agreed with the certified law"


# -- docs/design.md carries the same blocks ------------------------------------------------------------------
def test_design_md_holds_the_docstrings_blocks():
    design = (ROOT / "docs" / "design.md").read_text()
    in_design = L.blocks_in(design)
    missing = [b.fenced().splitlines()[0] for b in BLOCKS if b.fenced() not in design]
    assert missing == [], f"docs/design.md lacks (or has a different text of) {missing}"
    documented = {b.fenced() for b in BLOCKS}
    stale = [b.fenced().splitlines()[0] for b in in_design if b.fenced() not in documented]
    assert stale == [], f"docs/design.md has law blocks that no docstring has: {stale}"


def test_each_class_has_its_blocks_once():
    seen = [(b.cls, b.condition) for b in BLOCKS]
    assert len(seen) == len(set(seen))
    import rrarm.control as control
    for b in BLOCKS:
        assert hasattr(control, b.cls), f"law block of {b.cls}: no such controller class in rrarm.control"


# -- the evaluator itself --------------------------------------------------------------------------------------
@pytest.mark.parametrize("src, want", [
    ("Y^T @ s", "transpose(Y) @ s"),
    ("J^-1 @ x", "inv(J) @ x"),
    ("J^-T @ s", "transpose(inv(J)) @ s"),
    ("(J @ J^T + mu2 * I)^-1", "inv((J @ transpose(J) + mu2 * I))"),
    ("exp(S(r))^T", "transpose(exp(S(r)))"),
    ("k * (x(q)[0] - w)^+", "k * pos((x(q)[0] - w))"),
    ("mu_max^2 * (1 - (w / w0)^2)", "(mu_max)**2 * (1 - ((w / w0))**2)"),
])
def test_postfix_notation(src, want):
    assert L.rewrite(src) == want


def test_the_evaluator_refuses_what_is_not_in_the_notation():
    c = CASES[0].values[0]
    env = L.vocabulary(c, 0.0, np.zeros(2), np.zeros(2), np.zeros(0), {"q_d": np.zeros(2)}, BLOCKS)
    with pytest.raises(L.LawError, match="unknown symbol 'K_X'"):
        L.run(L.LawBlock("PD", None, "tau = -K_X @ q\n", ""), env)
    with pytest.raises(L.LawError, match="not in the notation"):
        L.run(L.LawBlock("PD", None, "tau = q.sum\n", ""), env)
    with pytest.raises(L.LawError, match="is not one assignment"):
        L.statements(L.LawBlock("PD", None, "tau == q\n", ""))
    with pytest.raises(L.LawError, match="unknown exponent"):
        L.rewrite("J^x")
    with pytest.raises(L.LawError, match="assigns no tau"):
        L.evaluate(c, 0.0, np.zeros(2), np.zeros(2), np.zeros(0), {"q_d": np.zeros(2)},
                   blocks=[L.LawBlock(type(c).__name__, None, "u = q\n", "")])


def test_a_law_that_leaves_a_state_out_is_refused():
    (param,) = [p for p in CASES if p.id == "adaptive"]
    c, scenario = param.values
    t, q, qd, xc, sig, _ = next(draws(c, scenario, 1))
    blocks = mutated("SlotineLi", "theta_hat_dot = -Gamma @ Y^T @ s", "u = s")
    with pytest.raises(L.LawError, match="assigns no theta_hat_dot"):
        L.evaluate(c, t, q, qd, xc, sig, blocks=blocks)
    blocks = mutated("SlotineLi", "theta_hat_dot = -Gamma @ Y^T @ s", "theta_hat_dot = 0")
    with pytest.raises(L.LawError, match="theta_hat_dot has 1 entries"):
        L.evaluate(c, t, q, qd, xc, sig, blocks=blocks)


def test_state_groups():
    assert [L.state_group(n) for n in ("theta_hat12", "pid_qd3_filt", "k_x1_2", "k_r_1", "y_m4", "m_hat")] == \
        ["theta_hat", "pid_qd_filt", "k_x1", "k_r", "y_m", "m_hat"]
