"""Conformance of every registered controller, plant and reference (rrarm.control.registry,
rrarm.sim.registry) on rr and planar3 where compatible: a scenario built from the entry's example
specs loads; the law's output shapes, initial_state size and state_names length agree; the law
compiled into a CasADi Function equals the same law evaluated numerically (DM) at random states,
and equals the certificate's formulation (the entry's certified_law, in NumPy from the robot's
numeric H, C, G, Y) where the entry gives one; plants' dynamics and outputs follow their declared
layout; references give one entry per joint.  A toy controller registered by this module (one
entry, no other file) is a scenario type and an rrarm-verify row ("no certificate")."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import casadi as ca
import numpy as np
import pytest

from rrarm.control.base import Stateless, trajectory_desired
from rrarm.control.registry import ControllerEntry, controllers, register_controller, unregister_controller
from rrarm.model.spec_types import Number, Spec
from rrarm.scenario.schema import ScenarioError, parse_scenario, scenario_class
from rrarm.sim.registry import plants, references

ROBOTS = {"rr": 2, "planar3": 3}


def scenario(robot: str, ctype: str, spec: dict, plant: str, reference: str | None = None):
    n = ROBOTS[robot]
    entry, p = controllers()[ctype], plants()[plant]
    ref = reference or entry.references[0]
    return parse_scenario({"name": "c", "robot": robot, "plant": {"type": p.types[0], **p.example(n)},
                           "reference": {"type": ref, **references()[ref].example(n, plant)},
                           "controller": {"type": ctype, **spec}, "simulation": {"t_final": 0.1}})


def controller_cases():
    out = []
    for name, entry in controllers().items():
        for robot in ROBOTS:
            if entry.task and robot != "rr":
                continue                           # task space: robot rr only (refused elsewhere, tested below)
            for plant in entry.plants:
                for k, spec in enumerate(entry.examples(ROBOTS[robot], plant)):
                    out.append(pytest.param(robot, name, spec, plant, id=f"{robot}-{name}{k}-{plant}"))
    return out


def test_every_entry_has_examples():
    for name, entry in controllers().items():
        assert entry.examples is not None, name
        assert entry.spec.model_fields["type"].annotation.__args__ == (name,), name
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
    rng = np.random.default_rng(7)
    for _ in range(3):
        tv, qv, qdv, xv = rng.uniform(0, 5), rng.normal(size=n), rng.normal(size=n), rng.normal(size=c.n_states)
        ev = {k: rng.normal() for k in extra}
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv, *ev.values())]
        sig_v = {**ref.signals(ca.DM(tv)), **{k: ca.DM(v) for k, v in ev.items()}}
        direct = c.law(ca.DM(tv), ca.DM(qv), ca.DM(qdv), ca.DM(xv), sig_v)
        for a, b in zip(compiled, direct):
            np.testing.assert_allclose(a, np.array(ca.DM(b)).ravel(), rtol=1e-12, atol=1e-9)
        if entry.certified_law is not None:
            certified = entry.certified_law(c, tv, qv, qdv, xv, _numeric(ref.signals(ca.DM(tv))))
            for a, b in zip(compiled, certified):
                np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", [k for k, e in controllers().items() if e.task])
def test_task_controllers_refused_off_rr(name):
    with pytest.raises(ScenarioError, match=f"controller.type: {name} needs as many task coordinates"):
        scenario("planar3", name, {}, "arm", "sinusoid")


def plant_cases():
    out = []
    for kind, entry in plants().items():
        users = [c for c in controllers().values() if kind in c.plants]
        for robot in ROBOTS:
            user = next((c for c in users if not (c.task and robot != "rr")), None)
            if user is not None:
                out.append(pytest.param(robot, kind, user.name, id=f"{robot}-{kind}"))
    return out


@pytest.mark.parametrize("robot, kind, ctype", plant_cases())
def test_plant_conforms(robot, kind, ctype):
    s = scenario(robot, ctype, controllers()[ctype].examples(ROBOTS[robot], kind)[0], kind)
    p = s.build_plant()
    assert isinstance(p, plants()[kind].plant_class)
    x = np.random.default_rng(3).normal(size=p.n_states)
    assert p.n_states == len(p.state_names()) == len(p.initial_state())
    q, qd = p.outputs(x)
    assert len(q) == len(qd) == p.n
    xdot = p.dynamics(ca.DM(x), ca.DM(np.ones(p.n)), ca.DM(p.parameter_vector()))
    assert xdot.shape == (p.n_states, 1)
    if kind in ("arm", "linear"):
        assert p.n_states == 2 * p.n and p.n == ROBOTS[robot]
        np.testing.assert_array_equal(np.concatenate([q, qd]), x)
        np.testing.assert_allclose(np.array(xdot).ravel()[:p.n], x[p.n:])      # qdot = qd
    if kind == "arm":
        # xdot = (qd, forward dynamics of the plant's true robot)  (eq. 5)
        np.testing.assert_allclose(np.array(xdot).ravel()[p.n:], p.robot.forward_dynamics(q, qd, np.ones(p.n)),
                                   rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("robot", ["rr_standard", "rp"])
def test_arm_plant_on_other_robots(robot):
    s = parse_scenario({"name": "c", "robot": robot, "plant": {"type": "arm"},
                        "reference": {"type": "pulses", **references()["pulses"].example(2, "arm")},
                        "controller": {"type": "mrac"}, "simulation": {"t_final": 0.1}})
    p = s.build_plant()
    x = np.random.default_rng(3).normal(size=p.n_states)
    q, qd = p.outputs(x)
    xdot = p.dynamics(ca.DM(x), ca.DM(np.ones(p.n)), ca.DM(p.parameter_vector()))
    np.testing.assert_allclose(np.array(xdot).ravel()[p.n:], p.robot.forward_dynamics(q, qd, np.ones(p.n)),
                               rtol=1e-10, atol=1e-10)


def reference_cases():
    out = []
    for kind in references():
        users = [c for c in controllers().values() if kind in c.references]
        for robot in ROBOTS:
            user = next((c for c in users if not (c.task and robot != "rr")), None)
            if user is not None:
                out.append(pytest.param(robot, kind, user.name, id=f"{robot}-{kind}"))
    return out


@pytest.mark.parametrize("robot, kind, ctype", reference_cases())
def test_reference_conforms(robot, kind, ctype):
    n, entry = ROBOTS[robot], controllers()[ctype]
    plant = entry.plants[-1] if entry.task else "arm"
    s = scenario(robot, ctype, entry.examples(n, plant)[0], plant, kind)
    ref = s.build_reference()
    assert isinstance(ref, references()[kind].reference_class)
    sig = ref.signals(ca.DM(0.7))
    joint = ("q_d", "qd_d", "qdd_d", "r")
    for key, value in sig.items():
        if key in joint:
            assert value.shape == (n, 1), key
    if not references()[kind].task:
        assert {"q_d", "qd_d", "qdd_d"} <= set(sig) or "r" in sig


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

    def build(self, plant_kind, robot=None):
        return ZeroTorque(robot.n if robot is not None else 2)


TOY = ControllerEntry("toy", ZeroTorque, ToySpec, plants=("arm",), examples=lambda n, plant: [{}])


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
    with pytest.raises(ScenarioError, match="type toy needs a sinusoid or setpoint reference, got pulses"):
        scenario("rr", "toy", {}, "arm", "pulses")
    with pytest.raises(ScenarioError, match="type toy runs on the rr_arm plant only"):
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
