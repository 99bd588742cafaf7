"""Scenarios on robots other than rr (the `robot:` key): every joint-space part sized by the robot,
bad sizes refused in one line naming the field and the expected size; operational-space and force
control refused off rr; the plant's truth and the controller's belief separate objects."""
from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.scenario.schema import ScenarioError, parse_scenario

P3 = {"name": "p3", "robot": "planar3", "plant": {"type": "arm"},
      "reference": {"type": "sinusoid", "amplitude": [0.4, -0.5, 0.3], "omega": [1.0, 1.5, 2.0]},
      "controller": {"type": "computed_torque"}, "simulation": {"t_final": 0.2}}
PULSE = {"high": 12.5, "period": 10.0, "width": 5.0}


def with_(base=P3, **changes):
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for dotted, value in changes.items():
        *head, last = dotted.split("__")
        node = out
        for key in head:
            node = node.setdefault(key, {})
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return out


def refused(data) -> str:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "s.yaml")
    text = str(info.value)
    assert "\n" not in text and text.startswith("s.yaml: ")
    return text


@pytest.mark.parametrize("changes, words", [
    ({"controller__K_D": [1.0, 2.0]}, ["controller.K_D", "length-3 list or a 3x3 matrix for robot planar3",
                                       "got shape (2,)"]),
    ({"controller": {"type": "adaptive", "Gamma": np.eye(6).tolist()}}, ["controller.Gamma", "9x9", "planar3"]),
    ({"controller": {"type": "adaptive", "theta_hat0": [0.0] * 11}}, ["controller.theta_hat0", "9 entries"]),
    ({"controller": {"type": "adaptive", "friction": True, "theta_hat0": [0.0] * 9}},
     ["controller.theta_hat0", "12 entries"]),
    ({"plant__params": {"m4": 1.0}}, ["plant.params", "'m4'", "known: m1 m2 m3"]),
    ({"plant__q0": [0.0, 0.1]}, ["plant.q0", "3 entries"]),
    ({"plant": {"type": "rr_arm"}}, ["plant", "rr_arm", "use type arm"]),
    ({"reference__amplitude": None}, ["reference", "amplitude: required for robot planar3"]),
    ({"reference": {"type": "setpoint", "q_d": [0.1, 0.2]}}, ["reference.q_d", "3 entries"]),
    ({"reference": {"type": "pulses", "r1": PULSE, "r2": PULSE}, "controller": {"type": "mrac"}},
     ["reference", "r3: required"]),
    ({"reference": {"type": "pulses", "r1": PULSE, "r2": PULSE, "r3": PULSE}, "controller": {"type": "pid"}},
     ["controller: gains.q1: required for robot planar3", "Table II"]),
    ({"controller": {"type": "opspace"}, "reference": {"type": "circle", "center": [0.9, 0.3], "radius": 0.2,
                                                       "period": 5.0}},
     ["controller.phi_d: required on robot planar3 (task coordinates x, y, phi)"]),
    ({"simulation__tau_max": [10.0, 10.0]}, ["simulation.tau_max", "3 numbers"]),
    ({"robot": "planar9"}, ["robot:", "no shipped robot 'planar9'"]),
])
def test_sizes_and_kinds_are_checked_against_the_robot(changes, words):
    text = refused(with_(**changes))
    for w in words:
        assert w in text, text


def test_the_paper_defaults_still_apply_to_rr():
    data = with_(robot="rr", plant={"type": "rr_arm"}, reference={"type": "sinusoid"})
    s = parse_scenario(data)
    assert s.build_reference().amplitude == (0.4, -0.5)


def test_truth_and_belief_are_separate_objects():
    s = parse_scenario(with_(plant={"type": "arm", "params": {"m3": 4.0}}, controller={"type": "computed_torque",
                                                                                       "model": {"m3": 3.0}}))
    plant, (ct,) = s.build_plant(), s.build_controllers().values()
    assert plant.robot is not ct.robot
    assert plant.robot.parameters["m3"] == 4.0 and ct.robot.parameters["m3"] == 3.0
    assert s.robot_model.parameters["m3"] == 2.5


def test_planar3_run_has_n_columns_and_its_own_payload():
    data = with_(events=[{"type": "payload", "time": 0.1, "mass": 1.0}])
    r = rrarm.simulate(parse_scenario(data))
    assert r.q.shape[1] == 3 and r.tau.shape[1] == 3
    cols = r.columns()
    assert [k for k in cols if k.startswith("tau")] == ["tau1", "tau2", "tau3"]
    names = rrarm.Robot.load("planar3").parameter_names
    before, after = dict(zip(names, r.p[0])), dict(zip(names, r.p[-1]))
    assert after["m3"] == pytest.approx(before["m3"] + 1.0)
    assert after["m1"] == before["m1"] and after["L3"] == before["L3"]


def test_computed_torque_on_rp_tracks_in_metres():
    s = rrarm.load_scenario(rrarm.__file__.rsplit("/rrarm/", 1)[0] + "/scenarios/rp_computed_torque.yaml")
    r = rrarm.simulate(s.with_horizon(2.0))
    assert np.abs(r.e[r.t >= 1.5]).max() < 1e-3
    assert np.abs(r.desired["q_d"][:, 1]).max() == pytest.approx(0.1, rel=1e-3)
