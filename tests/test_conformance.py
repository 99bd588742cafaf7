"""Conformance of every controller, plant and reference a scenario can name, on rr and planar3
(where compatible): the law's output shapes, initial_state size and state_names length agree,
and the law compiled into a CasADi Function equals the same law evaluated numerically (DM) at
random states; plants' dynamics and outputs follow their declared layout; references give one
entry per joint."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rrarm.scenario.schema import parse_scenario

PULSE = {"high": 12.5, "period": 10.0, "width": 5.0}
SIN3 = {"type": "sinusoid", "amplitude": [0.4, -0.5, 0.3], "omega": [1.0, 1.5, 2.0]}
BLOCK = {"Kp": -30.0, "Ki": -60.0, "Kd": -4.0, "N": 900.0}


def scenario(robot: str, controller: dict, plant="arm"):
    n = 2 if robot == "rr" else 3
    pulses = {"type": "pulses", **{f"r{i + 1}": PULSE for i in range(n)}}
    needs_r = controller["type"] in ("mrac", "pid", "hybrid")
    if controller["type"] in ("pid", "hybrid") and n != 2:
        controller = {**controller, "gains": {f"{k}{i + 1}": BLOCK for k in ("q", "qd") for i in range(n)}}
    ref = pulses if needs_r else ({"type": "sinusoid"} if n == 2 else SIN3)
    ptype = {"arm": "rr_arm" if robot == "rr" else "arm", "linear": "linear"}[plant]
    return parse_scenario({"name": "c", "robot": robot, "plant": {"type": ptype}, "reference": ref,
                           "controller": controller, "simulation": {"t_final": 0.1}})


CASES = [(r, c, plant) for r in ("rr", "planar3") for c, plant in (
    ({"type": "pd", "K_P": 100.0, "K_D": 20.0, "gravity_compensation": True}, "arm"),
    ({"type": "computed_torque"}, "arm"),
    ({"type": "adaptive"}, "arm"), ({"type": "adaptive", "friction": True}, "arm"),
    ({"type": "mrac"}, "arm"), ({"type": "mrac"}, "linear"),
    ({"type": "pid"}, "arm"), ({"type": "hybrid"}, "arm"))]


@pytest.mark.parametrize("robot, spec, plant", CASES,
                         ids=[f"{r}-{c['type']}{'-friction' if c.get('friction') else ''}-{p}" for r, c, p in CASES])
def test_controller_conforms(robot, spec, plant):
    s = scenario(robot, spec, plant)
    (c,) = s.build_controllers().values()
    arm, ref = s.build_plant(), s.build_reference()
    n = arm.n
    assert n == (2 if robot == "rr" else 3)
    assert len(c.initial_state()) == c.n_states == len(c.state_names())
    t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", c.n_states)
    sig = ref.signals(t)
    tau, xc_dot = c.law(t, q, qd, xc, sig)
    assert tau.shape == (n, 1) and xc_dot.shape == (c.n_states, 1)
    des = c.desired(t, xc, sig)
    assert des["q_d"].shape == (n, 1)
    f = ca.Function("law", [t, q, qd, xc], [tau, xc_dot])
    rng = np.random.default_rng(7)
    for _ in range(3):
        tv, qv, qdv, xv = rng.uniform(0, 5), rng.normal(size=n), rng.normal(size=n), rng.normal(size=c.n_states)
        compiled = [np.array(v).ravel() for v in f(tv, qv, qdv, xv)]
        direct = c.law(ca.DM(tv), ca.DM(qv), ca.DM(qdv), ca.DM(xv), ref.signals(ca.DM(tv)))
        for a, b in zip(compiled, direct):
            np.testing.assert_allclose(a, np.array(ca.DM(b)).ravel(), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("robot", ["rr", "rr_standard", "planar3", "rp"])
@pytest.mark.parametrize("plant", ["arm", "linear"])
def test_plant_conforms(robot, plant):
    s = scenario(robot if robot in ("rr", "planar3") else "rr", {"type": "mrac"}, plant)
    if robot not in ("rr", "planar3"):
        s = parse_scenario({"name": "c", "robot": robot, "plant": {"type": "arm" if plant == "arm" else "linear"},
                            "reference": {"type": "pulses", "r1": PULSE, "r2": PULSE}, "controller": {"type": "mrac"},
                            "simulation": {"t_final": 0.1}})
    p = s.build_plant()
    x = np.random.default_rng(3).normal(size=p.n_states)
    assert p.n_states == 2 * p.n == len(p.state_names()) == len(p.initial_state())
    q, qd = p.outputs(x)
    np.testing.assert_array_equal(np.concatenate([q, qd]), x)
    xdot = p.dynamics(ca.DM(x), ca.DM(np.ones(p.n)), ca.DM(p.parameter_vector()))
    assert xdot.shape == (p.n_states, 1)
    np.testing.assert_allclose(np.array(xdot).ravel()[:p.n], x[p.n:])      # qdot = qd
    if plant == "arm":
        # xdot = (qd, forward dynamics of the plant's true robot)  (eq. 5)
        np.testing.assert_allclose(np.array(xdot).ravel()[p.n:], p.robot.forward_dynamics(q, qd, np.ones(p.n)),
                                   rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("robot", ["rr", "planar3"])
@pytest.mark.parametrize("kind", ["sinusoid", "setpoint", "pulses"])
def test_reference_conforms(robot, kind):
    n = 2 if robot == "rr" else 3
    ref = {"sinusoid": {"type": "sinusoid"} if n == 2 else SIN3, "setpoint": {"type": "setpoint", "q_d": [0.1] * n},
           "pulses": {"type": "pulses", **{f"r{i + 1}": PULSE for i in range(n)}}}[kind]
    ctrl = {"type": "mrac"} if kind == "pulses" else {"type": "computed_torque"}
    s = parse_scenario({"name": "c", "robot": robot, "plant": {"type": "arm"}, "reference": ref, "controller": ctrl,
                        "simulation": {"t_final": 0.1}})
    sig = s.build_reference().signals(ca.DM(0.7))
    for key, value in sig.items():
        assert value.shape == (n, 1), key
