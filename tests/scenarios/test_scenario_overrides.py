"""Scenario.with_overrides({dotted path: value}): the documented way to change a gain from Python,
with the dotted paths of a sweep file, validated exactly as the file is -- compared with the file
edited by hand and loaded.  (A frozen scenario refuses assignment; model_copy(update=...) skips
validation, so a wrong shape or a non-physical parameter would run.)"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pydantic
import pytest
import yaml

import rrarm

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="module")
def adaptive():
    return rrarm.load_scenario(SCENARIOS / "adaptive.yaml")


def edited_file(tmp_path, name: str, edit) -> Path:
    data = yaml.safe_load((SCENARIOS / name).read_text())
    edit(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("path, value, edit", [
    ("controller.K_D", 50.0, lambda d: d["controller"].update(K_D=50.0)),
    ("controller.lam", [2.0, 3.0], lambda d: d["controller"].update(lam=[2.0, 3.0])),
    ("plant.params.m2", 3.5, lambda d: d["plant"].update(params={"m2": 3.5})),
    ("simulation.t_final", 20.0, lambda d: d["simulation"].update(t_final=20.0)),
    ("controller.K_D", -5.0, lambda d: d["controller"].update(K_D=-5.0)),   # a file may say so too
])
def test_override_equals_the_edited_file(adaptive, tmp_path, path, value, edit):
    got = adaptive.with_overrides({path: value})
    expected = rrarm.load_scenario(edited_file(tmp_path, "adaptive.yaml", edit))
    assert got.model_dump() == expected.model_dump()
    assert adaptive.controller.K_D == 100.0                     # the original is unchanged


def test_override_reaches_the_built_controller(adaptive):
    c = adaptive.with_overrides({"controller.K_D": 50.0}).build_controllers()["controller"]
    assert np.array_equal(c.K_D, 50.0 * np.eye(2))


def test_events_by_index(tmp_path):
    payload = rrarm.load_scenario(SCENARIOS / "payload.yaml")
    got = payload.with_overrides({"events[0].mass": 2.0})
    expected = rrarm.load_scenario(edited_file(tmp_path, "payload.yaml", lambda d: d["events"][0].update(mass=2.0)))
    assert got.model_dump() == expected.model_dump() and got.events[0].mass == 2.0


@pytest.mark.parametrize("overrides, message", [
    ({"controller.KD": 5.0}, r"adaptive.yaml: controller.KD: Extra inputs are not permitted"),
    ({"controller.K_D": "fast"}, r"adaptive.yaml: controller.K_D: "),
    ({"controller.K_D": [1.0, 2.0, 3.0]}, r"adaptive.yaml: controller.K_D: .*robot rr"),
    ({"events[0].mass": 2.0}, r"adaptive.yaml: events\[0\].mass: no such field"),
    ({"controller.K_D.x": 2.0}, r"adaptive.yaml: controller.K_D.x: no such field"),
    ({"controller..K_D": 2.0}, r"adaptive.yaml: controller..K_D: .*not a dotted path"),
    ({"plant.params.m2": -1.0}, r"adaptive.yaml: plant.params: m2 must be positive"),
    ({"plant.params.I2": -0.1}, r"adaptive.yaml: plant.params: I2 must be non-negative"),
    ({"simulation.t_final": 1e12}, r"adaptive.yaml: .*RK4 steps"),
])
def test_bad_override_is_a_scenario_error_naming_the_path(adaptive, overrides, message):
    with pytest.raises(rrarm.ScenarioError, match=message) as err:
        adaptive.with_overrides(overrides)
    assert "\n" not in str(err.value)


def test_overrides_must_be_a_mapping(adaptive):
    with pytest.raises(rrarm.ScenarioError, match="give a mapping of dotted paths"):
        adaptive.with_overrides([("controller.K_D", 5.0)])


def test_non_physical_spatial_override_is_refused():
    puma = rrarm.load_scenario(SCENARIOS / "puma560_adaptive.yaml")
    with pytest.raises(rrarm.ScenarioError, match=r"plant.params: link 6 \(Ixx6 .*not positive semi-definite"):
        puma.with_overrides({"plant.params.Ixx6": -1.0, "plant.params.Iyy6": -1.0, "plant.params.Izz6": -1.0})


def test_relative_robot_path_stays_relative_to_the_scenario_file(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "generated" / "rp", tmp_path / "arm", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "s.yaml").write_text((SCENARIOS / "rp_computed_torque.yaml").read_text().replace("robot: rp",
                                                                                                  "robot: ./arm"))
    monkeypatch.chdir(tmp_path)
    scenario = rrarm.load_scenario("s.yaml")                   # a relative path, then another folder
    monkeypatch.chdir(ROOT)
    changed = scenario.with_overrides({"controller.K_P": 10.0})
    assert changed.robot_model.folder == (tmp_path / "arm").resolve()


def test_assignment_is_refused_and_model_copy_is_not_the_way(adaptive):
    """Why with_overrides exists: the frozen model refuses assignment, and model_copy(update=...)
    takes a wrong shape without a word."""
    with pytest.raises(pydantic.ValidationError):
        adaptive.controller.K_D = 50.0
    unchecked = adaptive.model_copy(update={"controller": adaptive.controller.model_copy(update={"K_D": [1.0, 2.0, 3.0]})})
    assert unchecked.controller.K_D == [1.0, 2.0, 3.0]
    with pytest.raises(rrarm.ScenarioError):
        adaptive.with_overrides({"controller.K_D": [1.0, 2.0, 3.0]})


@pytest.mark.parametrize("horizon", [10.0, 250.0])
def test_overrides_after_a_new_horizon_keep_the_horizon_and_its_events(horizon):
    """scenario.with_horizon(T).with_overrides(...) runs on T with the events before T -- the same
    scenario as the file edited to t_final: T and the override (it ran the file's 400 s before)."""
    payload = rrarm.load_scenario(SCENARIOS / "payload.yaml")         # a grasp at 200 s
    changed = payload.with_horizon(horizon).with_overrides({"simulation.dt": 0.002})
    assert changed.simulation.t_final == horizon and changed.simulation.dt == 0.002
    assert [e.time for e in changed.events] == [e.time for e in payload.events if e.time < horizon]
    again = changed.with_overrides({"simulation.dt": 0.001})
    assert again.simulation.t_final == horizon and len(again.events) == len(changed.events)


def test_a_new_horizon_shorter_than_the_expect_horizon_drops_it():
    """mujoco_rr.yaml checks its bounds on 10 s; on 2 s that horizon is dropped (model and data alike),
    so an override of the 2 s scenario is still a valid scenario of 2 s."""
    s = rrarm.load_scenario(SCENARIOS / "mujoco_rr.yaml")
    assert s.expect.horizon == 10.0
    short = s.with_horizon(2.0)
    assert short.expect.horizon is None
    other = short.with_overrides({"plant": {"type": "rr_arm"}})
    assert other.simulation.t_final == 2.0 and other.expect.horizon is None and other.plant.type == "rr_arm"
    assert s.with_horizon(20.0).expect.horizon == 10.0
