"""Conformance of every registered controller, plant and reference (rrarm.control.registry,
rrarm.sim.registry) on rr and planar3 where compatible: a scenario built from the entry's example
specs loads; the law's output shapes, initial_state size and state_names length agree; the law
compiled into a CasADi Function equals the same law evaluated numerically (DM) at random states,
and equals the certificate's formulation in NumPy from the robot's numeric H, C, G, Y, which the
entry names (`certified_law`, written from the pieces of rrarm.control.certified) for every kind
(PD, computed torque, Slotine-Li with and without friction in theta, MRAC on the arm and the
linear plant, PID of eq. 27, hybrid PID + MRAC, with the reference model's states;
operational-space and force control on rr and planar3 (x, y, phi); opspace on the spatial elbow3
(x, y, z) and puma560 (the tip pose, its own NumPy pose law), regular and in the damping band),
also at non-default gains and for the simulator's twin law (its numbers an input w); broken
variants of those laws are caught; the PID blocks realise eq. 27 (Table II on rr) and the
reference model eq. 24 in the frequency domain.  A toy controller registered by this module (one
entry, no other file) is a scenario type and an rrarm-verify row ("no certificate")."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import casadi as ca
import numpy as np
import pytest

import certified_laws
from rrarm.control import certified
from rrarm.control.base import Stateless, trajectory_desired
from rrarm.control.registry import Certificate, ControllerEntry, controllers, register_controller, unregister_controller
from rrarm.model.spec_types import Number, Spec
from rrarm.scenario.schema import ScenarioError, parse_scenario, scenario_class
from rrarm.sim.registry import plants, references

ROBOTS = {"rr": 2, "planar3": 3}


def tracked(entry) -> list:
    """The references a controller's entry tracks (by their space and signals), in registry order."""
    return [k for k, e in references().items() if entry.tracks(e)]


def plants_of(entry) -> list:
    """The plants a controller's entry acts on (by their space and whether they are the robot)."""
    return [k for k, e in plants().items() if entry.runs_on(e)]


def scenario(robot: str, ctype: str, spec: dict, plant: str, reference: str | None = None):
    n = ROBOTS[robot]
    entry, p = controllers()[ctype], plants()[plant]
    ref = reference or tracked(entry)[0]
    return parse_scenario({"name": "c", "robot": robot, "plant": {"type": p.types[0], **p.example(n)},
                           "reference": {"type": ref, **references()[ref].example(n, p)},
                           "controller": {"type": ctype, **spec}, "simulation": {"t_final": 0.1}})


def controller_cases():
    out = []
    for name, entry in controllers().items():
        for robot in ROBOTS:
            for plant in plants_of(entry):
                if plant == "mass_spring" and robot != "rr":
                    continue                       # the 1-DOF model of eq. 16: no robot
                for k, spec in enumerate(entry.examples(ROBOTS[robot], plants()[plant])):
                    out.append(pytest.param(robot, name, spec, plant, id=f"{robot}-{name}{k}-{plant}"))
    return out


def test_every_entry_has_examples():
    for name, entry in controllers().items():
        assert entry.examples is not None, name
        assert tracked(entry) and plants_of(entry), name
    for kind, entry in plants().items():
        assert entry.example is not None and kind in entry.types, kind
    assert all(e.example is not None for e in references().values())
    assert set(controllers()) >= {"pd", "computed_torque", "adaptive", "mrac", "pid", "hybrid", "opspace", "force"}


def _numeric(sig: dict) -> dict:
    return {k: np.array(ca.DM(v)).ravel() for k, v in sig.items()}


@pytest.mark.parametrize("robot, ctype, spec, plant", controller_cases())
def test_controller_conforms(robot, ctype, spec, plant):
    s = scenario(robot, ctype, spec, plant)
    (c,) = s.build_controllers().values()
    entry = controllers()[ctype]
    assert isinstance(c, entry.law_class)
    arm, ref = s.build_plant(), s.build_reference()
    n = arm.n
    assert n == (2 if robot == "rr" else 3)
    assert len(c.initial_state()) == c.n_states == len(c.state_names())
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    extra = {k: ca.SX.sym(k) for k in ("f_e", "fd_e")} if plant == "mass_spring" else {}
    sig = {**ref.signals(t), **extra}
    tau, xc_dot = c.law(t, q, qd, xc, sig)
    assert tau.shape == (n, 1) and xc_dot.shape == (c.n_states, 1)
    des = c.desired(t, xc, sig)
    assert all(v.shape[0] >= 1 for v in des.values())
    f = ca.Function("law", [t, q, qd, xc, *extra.values()], [tau, xc_dot])
    laws = [entry.certified_law]
    rng = np.random.default_rng(7)
    for _ in range(3):
        # t over two periods of the pulse examples (both levels of r)
        tv, qv, qdv, xv = rng.uniform(0, 20), rng.normal(size=n), rng.normal(size=n), rng.normal(size=c.n_states)
        ev = {k: rng.normal() for k in extra}
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv, *ev.values())]
        sig_v = {**ref.signals(ca.DM(tv)), **{k: ca.DM(v) for k, v in ev.items()}}
        direct = c.law(ca.DM(tv), ca.DM(qv), ca.DM(qdv), ca.DM(xv), sig_v)
        for a, b in zip(compiled, direct):
            np.testing.assert_allclose(a, np.array(ca.DM(b)).ravel(), rtol=1e-12, atol=1e-9)
        for law in laws:
            certified = law(c, tv, qv, qdv, xv, {**_numeric(ref.signals(ca.DM(tv))), **_numeric(ev)})
            for a, b in zip(compiled, certified):
                np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", [k for k, e in controllers().items() if e.space == "task"])
def test_task_controllers_on_planar3_need_its_orientation(name):
    """planar3's task coordinates are (x, y, phi): the law needs phi_d (robots without square task
    coordinates are refused: tests/numeric/test_task_space.py)."""
    plant = "arm" if name == "opspace" else "arm_wall"
    spec = {k: v for k, v in controllers()[name].examples(3, plants()[plant])[0].items() if k != "phi_d"}
    with pytest.raises(ScenarioError, match="controller.phi_d: required on robot planar3"):
        scenario("planar3", name, spec, plant)


# -- every law tied to its certified law (the entry's, rrarm.control.certified) ------------------------------
def test_every_built_law_has_a_certified_law():
    """The entry's law for the kind, and for every law object a built controller holds (the inner
    law of a reference model, the parts of a sum) its class's: no class slips through."""
    for name, entry in controllers().items():
        assert callable(entry.certified_law), name
        for robot in ROBOTS:
            for plant in plants_of(entry):
                if plant == "mass_spring" and robot != "rr":
                    continue
                for spec in entry.examples(ROBOTS[robot], plants()[plant]):
                    (c,) = scenario(robot, name, spec, plant).build_controllers().values()
                    assert certified_laws.law_of(c) is entry.certified_law, name
                    inner = [c.inner] if hasattr(c, "inner") else [c]
                    for part in [*inner, *getattr(inner[0], "parts", ())]:
                        certified_laws.law_of(part)


def _theta_size(robot: str, friction: bool) -> int:
    from rrarm.model.robot import Robot
    r = Robot.load(robot)
    return len(r.theta_friction_names if friction else r.theta_names)


def variant_cases():
    """Non-default gains for every tied kind (full matrices, a reference model other than eq. 24's,
    friction in theta, gains other than Table II), so that every field the laws read is exercised."""
    out = []
    for robot, n in ROBOTS.items():
        full = (4.0 * np.eye(n) + 0.5).tolist()                       # symmetric, not diagonal
        diag = [3.0 + i for i in range(n)]
        W = {"a_m1": 6.0, "a_m0": 13.0, "b_m": 2.0}
        gains = {**{f"q{i + 1}": {"Kp": -20.0 - i, "Ki": -40.0, "Kd": -2.0 - 0.5 * i, "N": 300.0 + 50 * i}
                    for i in range(n)},
                 **{f"qd{i + 1}": {"Kp": -1.5, "Ki": -60.0 - i, "Kd": -0.2, "N": 80.0} for i in range(n)}}
        linear = {"gamma": 3.0, "Q": [[2.0, 0.5], [0.5, 1.0]], "k0": [0.1, -0.2, 0.3]}

        def adaptive(friction):
            p = _theta_size(robot, friction)
            return {"friction": friction, "K_D": full, "lam": diag, "Gamma": [1.0 + 0.5 * k for k in range(p)]}
        cases = [("pd", {"K_P": full, "K_D": diag, "gravity_compensation": True, "model": {"m1": 12.0}}, "arm"),
                 ("computed_torque", {"K_P": diag, "K_D": full, "model": {"m2": 3.0, "d1": 0.4}}, "arm"),
                 ("adaptive", adaptive(True), "arm"), ("adaptive", adaptive(False), "arm"),
                 ("mrac", {"adaptive": adaptive(True), "reference_model": W}, "arm"),
                 ("mrac", {"adaptive": adaptive(False), "reference_model": W}, "arm"),
                 ("mrac", {"linear": linear, "reference_model": W}, "linear"),
                 ("pid", {"gains": gains, "reference_model": W}, "arm"),
                 ("pid", {"gains": gains, "reference_model": W}, "linear"),
                 ("hybrid", {"adaptive": adaptive(True), "gains": gains, "reference_model": W}, "arm"),
                 ("hybrid", {"linear": linear, "gains": gains, "reference_model": W}, "linear")]
        for k, (ctype, spec, plant) in enumerate(cases):
            out.append(pytest.param(robot, ctype, spec, plant, id=f"{robot}-{ctype}-v{k}-{plant}"))
    return out


def assert_compiled_is_certified(c, law, n: int, model_reference: bool, seed: int = 11, draws: int = 4,
                                 twin: bool = False):
    """The law compiled into a CasADi Function, at random t, q, qd, internal states and reference
    signals (r for a model-reference law, else q_d, qd_d, qdd_d), equals law(c, ...) to rtol 1e-9.
    twin: compile the law the simulator compiles instead, that of c's symbolic twin over its numbers
    w (rrarm.sim.twin), evaluated at c's w."""
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    sig = {k: ca.SX.sym(k, n) for k in (("r",) if model_reference else ("q_d", "qd_d", "qdd_d"))}
    inputs, w, compiled_law = [t, q, qd, xc, *sig.values()], None, c
    if twin:
        from rrarm.sim import twin as twins
        w = twins.describe(c)[1]
        w_sym = ca.SX.sym("w", len(w))
        inputs, compiled_law = [*inputs, w_sym], twins.twin(c, w_sym)
    f = ca.Function("law", inputs, list(compiled_law.law(t, q, qd, xc, sig)))
    rng = np.random.default_rng(seed)
    for _ in range(draws):
        tv, qv, qdv, xv = rng.uniform(0, 20), rng.normal(size=n), rng.normal(size=n), rng.normal(size=c.n_states)
        sv = {k: rng.normal(size=n) for k in sig}
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv, *sv.values(), *([w] if w is not None else []))]
        for a, b in zip(compiled, law(c, tv, qv, qdv, xv, sv), strict=True):
            np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("robot, ctype, spec, plant", variant_cases())
def test_compiled_law_is_the_certified_law_at_other_gains(robot, ctype, spec, plant):
    (c,) = scenario(robot, ctype, spec, plant).build_controllers().values()
    entry = controllers()[ctype]
    assert_compiled_is_certified(c, entry.certified_law, ROBOTS[robot], entry.model_reference)


@pytest.mark.parametrize("robot, ctype, spec, plant",
                         [p for p in controller_cases() if controllers()[p.values[1]].space == "joint"] + variant_cases())
def test_the_simulators_twin_law_is_the_certified_law(robot, ctype, spec, plant):
    """The closed loop compiles the law of a twin whose numbers are an input w (rrarm.sim.twin):
    at the controller's w it is the certified law too (task-space laws: test_task_space_twin_law)."""
    (c,) = scenario(robot, ctype, spec, plant).build_controllers().values()
    entry = controllers()[ctype]
    assert_compiled_is_certified(c, entry.certified_law, ROBOTS[robot], entry.model_reference, draws=2, twin=True)


def test_state_layout_is_the_certified_laws():
    """The certified laws read xc in the order the state names give: W_m's y_m, yd_m, then the
    inner law's (theta_hat; k_x1, k_x2, k_r per joint; integrator and filter per PID block)."""
    for robot, n in ROBOTS.items():
        p = _theta_size(robot, False)
        (c,) = scenario(robot, "hybrid", controllers()["hybrid"].examples(n, plants()["arm"])[0], "arm").build_controllers().values()
        blocks = [f"q{i + 1}" for i in range(n)] + [f"qd{i + 1}" for i in range(n)]
        assert c.state_names() == ([f"y_m{i + 1}" for i in range(n)] + [f"yd_m{i + 1}" for i in range(n)]
                                   + [f"theta_hat{k + 1}" for k in range(p)]
                                   + [f"pid_{b}_{z}" for b in blocks for z in ("int", "filt")])
        (c,) = scenario(robot, "mrac", {}, "linear").build_controllers().values()
        assert c.state_names()[2 * n:] == [f"k_{z}_{j + 1}" for j in range(n) for z in ("x1", "x2", "r")]


# broken variants: one slip in a piece of the certified laws; the comparison must catch it
def _printed_s(lam, q, qd, sig):           # the paper's printed s = edot - lambda e (docs/design.md §3)
    e, edot = q - sig["q_d"], qd - sig["qd_d"]
    return edot - lam @ e, sig["qd_d"] + lam @ e, sig["qdd_d"] + lam @ edot


def _filter_sign(Kp, Ki, Kd, N, x, z_int, z_filt):
    return Kp * x + Ki * z_int + Kd * N * (x - z_filt), x, N * (z_filt - x)


def _derivative_unfiltered(Kp, Ki, Kd, N, x, z_int, z_filt):
    return Kp * x + Ki * z_int + Kd * N * x, x, N * (x - z_filt)


BROKEN = {
    "printed_s": ("sliding", _printed_s),
    "adaptation_sign": ("adaptation", lambda Gamma, Y, s: Gamma @ (Y.T @ s)),
    "edot_sign": ("errors", lambda q, qd, sig: (q - sig["q_d"], qd + sig["qd_d"])),
    "filter_sign": ("pid_block", _filter_sign),
    "derivative_unfiltered": ("pid_block", _derivative_unfiltered),
    "W_m_damping_sign": ("reference_model_ydd", lambda a1, a0, b, y, yd, r: a1 * yd - a0 * y + b * r),
    "W_m_gain_dropped": ("reference_model_ydd", lambda a1, a0, b, y, yd, r: -a1 * yd - a0 * y + r),
    "lyapunov_transposed": ("lyapunov_P", lambda A, Q, solve=certified.lyapunov_P: solve(A.T, Q)),
    "P_times_wrong_b": ("B_COMPANION", np.array([1.0, 0.0])),
}
BROKEN_CASES = [("printed_s", "adaptive", {}, "arm"), ("printed_s", "mrac", {}, "arm"),
                ("printed_s", "hybrid", {}, "arm"), ("adaptation_sign", "adaptive", {"friction": True}, "arm"),
                ("adaptation_sign", "mrac", {}, "arm"), ("edot_sign", "computed_torque", {}, "arm"),
                ("filter_sign", "pid", {}, "arm"), ("filter_sign", "hybrid", {}, "linear"),
                ("derivative_unfiltered", "pid", {}, "linear"), ("W_m_damping_sign", "mrac", {}, "linear"),
                ("W_m_damping_sign", "pid", {}, "arm"), ("W_m_gain_dropped", "hybrid", {"reference_model": {"b_m": 2.0}}, "arm"),
                ("lyapunov_transposed", "mrac", {}, "linear"), ("lyapunov_transposed", "hybrid", {}, "linear"),
                ("P_times_wrong_b", "mrac", {}, "linear")]


@pytest.mark.parametrize("slip, ctype, spec, plant", BROKEN_CASES, ids=[f"{b[0]}-{b[1]}-{b[3]}" for b in BROKEN_CASES])
def test_a_broken_certified_law_is_caught(slip, ctype, spec, plant, monkeypatch):
    entry = controllers()[ctype]
    (c,) = scenario("rr", ctype, spec, plant).build_controllers().values()
    assert_compiled_is_certified(c, entry.certified_law, 2, entry.model_reference)      # sound as written
    monkeypatch.setattr(certified, *BROKEN[slip])
    with pytest.raises(AssertionError, match="Not equal to tolerance"):
        assert_compiled_is_certified(c, entry.certified_law, 2, entry.model_reference)


# -- the frequency domain: eq. 27 and eq. 24 from the compiled laws' linear parts -----------------------
def _transfer(A, B, C, D, s):
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


def _jacobians(outputs, inputs):
    """Numeric Jacobians of SX expressions linear in their inputs (evaluated at zero)."""
    f = ca.Function("j", inputs, [ca.jacobian(o, i) for o in outputs for i in inputs])
    return [np.array(m) for m in f.call([np.zeros(i.shape) for i in inputs])]


FREQUENCIES = (0.05j, 1.3j, 7.0j, 900.0j, 2.0 + 3.0j)


@pytest.mark.parametrize("robot", ROBOTS)
def test_pid_blocks_realise_eq27(robot):
    """u = C(s) x per block, C(s) = Kp + Ki / s + Kd N / (1 + N / s) (eq. 27 as printed), from the
    compiled PID's state-space matrices (any realisation); on rr the default blocks are Table II."""
    n = ROBOTS[robot]
    (c,) = scenario(robot, "pid", controllers()["pid"].examples(n, plants()["arm"])[0], "arm").build_controllers().values()
    pid = c.inner
    if robot == "rr":
        assert {b: (k.Kp, k.Ki, k.Kd, k.N) for b, k in pid.blocks.items()} == certified_laws.TABLE_II_PAPER
    q, qd, xc = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", pid.n_states)
    zero = ca.DM.zeros(n, 1)
    tau, xc_dot = pid.law(ca.SX.sym("t"), q, qd, xc, {"q_d": zero, "qd_d": zero, "qdd_d": zero})
    x = ca.vertcat(q, qd)                                          # (e, edot) with q_d = qd_d = 0
    A, B, C, D = _jacobians([xc_dot, tau], [xc, x])
    blocks = [f"q{i + 1}" for i in range(n)] + [f"qd{i + 1}" for i in range(n)]
    for s in FREQUENCIES:
        expected = np.zeros((n, 2 * n), complex)
        for k, name in enumerate(blocks):
            b = pid.blocks[name]
            expected[k % n, k] = b.Kp + b.Ki / s + b.Kd * b.N / (1 + b.N / s)
        np.testing.assert_allclose(_transfer(A, B, C, D, s), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("W", [{}, {"a_m1": 6.0, "a_m0": 13.0, "b_m": 2.0}])
def test_reference_model_realises_eq24(W):
    """q_d = W_m(s) r per joint, W_m = b_m / (s^2 + a_m1 s + a_m0); by default eq. 24's 1/(s^2 + 8 s + 25)."""
    n = 2
    (c,) = scenario("rr", "mrac", {"reference_model": W}, "arm").build_controllers().values()
    xc, r = ca.SX.sym("xc", c.n_states), ca.SX.sym("r", n)
    _, xc_dot = c.law(ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), xc, {"r": r})
    x_m = xc[:2 * n]
    A, B = _jacobians([xc_dot[:2 * n]], [x_m, r])
    assert not np.any(_jacobians([xc_dot[:2 * n]], [xc[2 * n:]])[0])       # W_m does not see the inner law
    C = np.hstack([np.eye(n), np.zeros((n, n))])                            # q_d = y_m
    a_m1, a_m0, b_m = (W.get(k, d) for k, d in zip(("a_m1", "a_m0", "b_m"), certified_laws.EQ24))
    for s in FREQUENCIES:
        np.testing.assert_allclose(_transfer(A, B, C, np.zeros((n, n)), s),
                                   b_m / (s ** 2 + a_m1 * s + a_m0) * np.eye(n), rtol=1e-9, atol=1e-15)


# -- a new controller is one module: a zero-torque law, its spec, no certificate --------------------------
@dataclass(frozen=True)
class ZeroTorque(Stateless):
    n: int = 2
    name: ClassVar[str] = "toy"

    def law(self, t, q, qd, xc, ref):
        return 0 * q, ca.DM.zeros(0, 1)

    desired = staticmethod(trajectory_desired)


class ToySpec(Spec):
    type: Literal["toy"]
    scale: Number = 1.0

    def build(self, plant, robot=None):
        return ZeroTorque(robot.n if robot is not None else 2)


def zero_torque(c, t, q, qd, xc, sig):
    return np.zeros(len(q)), np.zeros(0)


TOY = ControllerEntry("toy", ZeroTorque, ToySpec, space="joint", consumes=("q_d",), plant_spaces=("joint",),
                      needs_robot=True, certificate=Certificate(title="a toy"), certified_law=zero_torque,
                      exportable=True, examples=lambda n, plant: [{}])


@pytest.fixture
def toy():
    register_controller(TOY)
    try:
        yield TOY
    finally:
        unregister_controller("toy")


TOY_FILE = """name: toy
robot: {robot}
plant: {{type: arm}}
reference: {reference}
controller: {{type: toy}}
simulation: {{t_final: 0.05}}
"""


def test_a_registered_controller_is_a_scenario_type_and_a_verify_row(toy, tmp_path, capsys):
    from rrarm.cli.verify import main
    from rrarm.stability.verify import verify_scenario
    for robot in ROBOTS:
        s = scenario(robot, "toy", {}, "arm")
        (c,) = s.build_controllers().values()
        assert isinstance(c, ZeroTorque) and c.n == ROBOTS[robot]
        (check,) = verify_scenario(s)
        assert not check.available and check.failures == ["no certificate for controller type 'toy'"]
    assert "toy" in str(scenario_class().model_json_schema())
    # its fields' errors are one line with the tag dropped from the path; its kinds are checked
    with pytest.raises(ScenarioError, match=r"^<scenario>: controller\.scale: must be a number, got the string 'x'$"):
        scenario("rr", "toy", {"scale": "x"}, "arm")
    with pytest.raises(ScenarioError, match=r"type toy needs a sinusoid, fourier or setpoint reference, got pulses"):
        scenario("rr", "toy", {}, "arm", "pulses")
    with pytest.raises(ScenarioError, match="type toy runs on plant arm or mujoco, got linear"):
        scenario("rr", "toy", {}, "linear")
    path = tmp_path / "toy.yaml"
    path.write_text(TOY_FILE.format(robot="planar3", reference="{type: setpoint, q_d: [0.1, 0.2, 0.3]}"))
    code = main([str(path)])
    out = capsys.readouterr().out
    assert code == 1 and "no certificate for controller type 'toy'" in out


def test_the_toy_is_gone_when_unregistered():
    from rrarm.scenario.schema import Scenario
    assert "toy" not in controllers() and scenario_class() is Scenario
    with pytest.raises(ScenarioError, match="^<scenario>: controller: Input tag 'toy' found using 'type' does not "
                                            "match any of the expected tags: 'pd', "):
        parse_scenario({"name": "c", "plant": {"type": "rr_arm"}, "reference": {"type": "sinusoid"},
                        "controller": {"type": "toy"}, "simulation": {"t_final": 0.1}})


# task space: a slip in the certified law's Y_x (the J^-T and the Jdot term dropped) must be caught
def _task_law_matches(robot, ctype, plant, spec=None, twin=False, band=False) -> None:
    """The compiled law (twin: the simulator's, over its numbers w) equals the certified law at
    regular states (band: also in the singularity band, where the adaptation is held)."""
    n, entry = ROBOTS[robot], controllers()[ctype]
    s = scenario(robot, ctype, entry.examples(n, plants()[plant])[0] if spec is None else spec, plant)
    (c,) = s.build_controllers().values()
    ref = s.build_reference()
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    extra = {k: ca.SX.sym(k) for k in ("f_e", "fd_e")} if plant == "mass_spring" else {}
    inputs, law, w = [t, q, qd, xc, *extra.values()], c, []
    if twin:
        from rrarm.sim import twin as twins
        w = [twins.describe(c)[1]]
        w_sym = ca.SX.sym("w", len(w[0]))
        inputs, law = [*inputs, w_sym], twins.twin(c, w_sym)
    f = ca.Function("law", inputs, list(law.law(t, q, qd, xc, {**ref.signals(t), **extra})))
    rng = np.random.default_rng(11)
    for k in range(4 if band else 3):
        tv, qv, qdv, xv = rng.uniform(0, 5), rng.normal(size=n), rng.normal(size=n), rng.normal(size=c.n_states)
        qv[1] = 0.05 if k == 3 else 1.2                   # regular: |sin q2| > w0; in the band: < w0
        ev = {key: rng.normal() for key in extra}
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv, *ev.values(), *w)]
        sig = {**_numeric(ref.signals(ca.DM(tv))), **_numeric(ev)}
        for a, b in zip(compiled, entry.certified_law(c, tv, qv, qdv, xv, sig), strict=True):
            np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-9, atol=1e-9)
        if k == 3 and plant != "mass_spring":
            assert not compiled[1].any()                  # in the band: the adaptation is held


@pytest.mark.parametrize("robot, ctype, spec, plant",
                         [p for p in controller_cases() if controllers()[p.values[1]].space == "task"])
def test_task_space_twin_law(robot, ctype, spec, plant):
    """opspace and force are on the one-loop-per-structure path: the law of their twin over w
    (gains, theta_hat0, the belief's p, damping, phi_d, k_e, wall_x, the force profile's numbers)
    is the certified law, regular and in the damping band."""
    _task_law_matches(robot, ctype, plant, spec, twin=True, band=True)


@pytest.mark.parametrize("robot, ctype, plant", [("rr", "opspace", "arm"), ("planar3", "opspace", "arm"),
                                                 ("planar3", "force", "arm_wall")])
def test_a_broken_task_regressor_is_caught(robot, ctype, plant, monkeypatch):
    _task_law_matches(robot, ctype, plant)                 # sound as written
    monkeypatch.setattr(certified, "task_regressor",
                        lambda r, q, qd, xrd, xrdd, Jinv: r.Y(q, qd, Jinv @ xrd, Jinv @ xrdd))
    with pytest.raises(AssertionError, match="Not equal to tolerance"):
        _task_law_matches(robot, ctype, plant)


# -- spatial robots: the tip position (elbow3) and the tip pose (puma560), regular and in the damping band --
SPATIAL = {
    "elbow3": {"robot": "elbow3", "plant": {"type": "arm", "q0": [0.24498, 0.77962, -1.63333]},
               "reference": {"type": "circle", "center": [0.6, 0.0, 0.45], "radius": 0.15, "period": 4.0,
                             "plane": "yz"},
               "controller": {"type": "opspace", "K_D": [60.0, 80.0, 100.0], "lam": [8.0, 10.0, 12.0], "Gamma": 20.0}},
    "puma560": {"robot": "puma560", "plant": {"type": "arm", "q0": [-1.49865, 0.799, 0.40201, 1.29972, 1.29852, -0.20066]},
                "reference": {"type": "circle", "center": [0.1, -0.685, -0.134], "radius": 0.1, "period": 4.0,
                              "plane": "xz"},
                "controller": {"type": "opspace", "orientation_d": [0.996, 1.4251, 0.4837],
                               "K_D": [200.0, 150.0, 100.0, 0.05, 0.04, 0.03], "lam": [10.0, 9.0, 8.0, 7.0, 6.0, 5.0],
                               "Gamma": 2.0}},
}


def _spatial_law(robot: str):
    s = parse_scenario({"name": "c", **SPATIAL[robot], "simulation": {"t_final": 0.1}})
    (c,) = s.build_controllers().values()
    ref, n = s.build_reference(), c.n
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    return c, ref, ca.Function("law", [t, q, qd, xc], list(c.law(t, q, qd, xc, ref.signals(t))))


def _spatial_matches(robot: str) -> None:
    c, ref, f = _spatial_law(robot)
    n, q0 = c.n, np.array(SPATIAL[robot]["plant"]["q0"])
    rng = np.random.default_rng(13)
    singular = q0.copy()
    singular[2 if n == 3 else 4] = 1e-3          # elbow3: the elbow stretched; PUMA: the wrist (q5 = 0)
    for k in range(4):
        qv = singular if k == 3 else q0 + rng.normal(0, 0.1, n)
        tv, qdv, xv = rng.uniform(0, 5), rng.normal(0, 0.5, n), rng.normal(size=c.n_states)
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv)]
        expected = controllers()["opspace"].certified_law(c, tv, qv, qdv, xv, _numeric(ref.signals(ca.DM(tv))))
        for a, b in zip(compiled, expected):
            np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-9, atol=1e-9)
        if k == 3:
            assert not compiled[1].any()          # in the band: the adaptation is held


@pytest.mark.parametrize("robot", SPATIAL)
def test_spatial_opspace_is_the_certified_law(robot):
    _spatial_matches(robot)


def test_a_broken_certified_pose_law_is_caught(monkeypatch):
    """The certified pose law with a wrong rate of e_o (eta replaced by 2 in E = 1/2 (eta I - S(e_o))) must
    disagree: the compiled qrdd is the exact derivative of qrd, that one is not."""
    _spatial_matches("puma560")
    real = certified.quaternion
    monkeypatch.setattr(certified, "quaternion", lambda R: (2.0, real(R)[1]))   # E = 1/2 (2 I - S(e_o))
    with pytest.raises(AssertionError, match="Not equal to tolerance"):
        _spatial_matches("puma560")
