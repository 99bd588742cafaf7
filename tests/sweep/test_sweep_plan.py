"""Plans, without running anything: the shipped sweep files validate, grids expand in file order,
Monte-Carlo inputs are numpy.random.default_rng(seed)'s draws made in the parent, chunks are
fixed by the plan."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from rrarm.scenario.schema import parse_scenario
from rrarm.sweep.plan import make_plan

SHIPPED = ["sweep_payload.yaml", "sweep_gains.yaml"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_sweep_files_plan(name, paths_root, cli):
    path = paths_root / "scenarios" / name
    raw = yaml.safe_load(path.read_text())
    plan = make_plan(path)
    compare = yaml.safe_load((path.parent / raw["base"]).read_text()).get("compare")
    labels = raw.get("controllers") or (list(compare) if compare else None)
    if "monte_carlo" in raw:
        points = raw["monte_carlo"]["draws"]
    else:
        points = int(np.prod([len(v) if isinstance(v, list) else v["linspace"][2] for v in raw["grid"].values()]))
    assert len(plan.runs) == points * (len(labels) if labels else 1)
    assert sorted(r for c in plan.chunks for r in c.runs) == list(range(len(plan.runs)))
    # one run per controller validates with the scenario parser (no simulation)
    for label in plan.controllers:
        run = next(r for r in plan.runs if r.controller == label)
        assert "compare" not in run.scenario
        if compare:
            assert run.scenario["controller"]["type"] == compare[label]["type"]
        parse_scenario(run.scenario, str(plan.base_path))
    code, out, err = cli(path, "--dry-run")
    assert code == 0, err
    assert f"{len(plan.runs)} runs" in out


def test_payload_sweep_draws_stay_inside_their_supports(paths_root):
    plan = make_plan(paths_root / "scenarios" / "sweep_payload.yaml")
    masses = np.array([r.scenario["events"][0]["mass"] for r in plan.runs])
    assert masses.min() >= 0.01 and masses.max() <= 5.0 and masses.max() > 4.0 and masses.min() < 1.0
    m2 = np.array([r.scenario["plant"]["params"]["m2"] for r in plan.runs])
    assert np.all(np.abs(m2 / 2.5 - 1) <= 0.1) and m2.std() > 0     # nominal m2 = 2.5 kg (paper VI.B)
    # every controller sees the same draws
    by = {c: [r.inputs for r in plan.runs if r.controller == c] for c in plan.controllers}
    assert by["pid"] == by["mrac"] == by["hybrid"]


MC = """
name: mc
base: {scenarios}/compare.yaml
overrides:
  simulation.t_final: 1.0
  events: [{type: payload, time: 0.5, mass: 1.0}]
controllers: [mrac, pid]
monte_carlo:
  seed: SEED
  draws: 5
  vary:
    events[0].mass: {uniform: [0.5, 3.0]}
    plant.params.m2: {within_pct: 10}
    plant.q0: {normal: [0.0, 0.02], size: 2}
metrics: [max_abs_e_settled]
"""


def test_monte_carlo_inputs_are_the_seeded_generators_draws(tmp_path, sweep_file):
    plan = make_plan(sweep_file(tmp_path, MC.replace("SEED", "7")))
    rng = np.random.default_rng(7)        # the file's fields in order, all draws of a field at once
    mass, u, q0 = rng.uniform(0.5, 3.0, 5), rng.uniform(-10, 10, 5), rng.normal(0.0, 0.02, (5, 2))
    for label in ("mrac", "pid"):
        runs = [r for r in plan.runs if r.controller == label]
        assert [r.point for r in runs] == list(range(5))
        np.testing.assert_array_equal([r.inputs["events[0].mass"] for r in runs], mass)
        np.testing.assert_array_equal([r.scenario["events"][0]["mass"] for r in runs], mass)
        np.testing.assert_array_equal([r.inputs["plant.params.m2"] for r in runs], 2.5 * (1 + u / 100))
        np.testing.assert_array_equal([[r.inputs["plant.q0[0]"], r.inputs["plant.q0[1]"]] for r in runs], q0)
        np.testing.assert_array_equal([r.scenario["plant"]["q0"] for r in runs], q0)
    assert [r.controller for r in plan.runs] == ["mrac"] * 5 + ["pid"] * 5
    assert plan.runs[0].scenario["controller"]["type"] == "mrac"
    again = make_plan(sweep_file(tmp_path, MC.replace("SEED", "7"), "again.yaml"))
    assert again.digest == plan.digest and [c.id for c in again.chunks] == [c.id for c in plan.chunks]
    other = make_plan(sweep_file(tmp_path, MC.replace("SEED", "8"), "other.yaml"))
    assert other.runs[0].inputs != plan.runs[0].inputs and other.digest != plan.digest


GRID = """
name: grid
base: {scenarios}/adaptive.yaml
overrides: {simulation.t_final: 1.0}
grid:
  controller.K_D: [50.0, 100.0, 150.0]
  controller.Gamma: {scale: [0.5, 2.0]}
  controller.lam: {linspace: [2.0, 4.0, 2]}
metrics: [max_abs_e_settled, "joints[1].iae"]
chunk_runs: 5
"""


def test_grid_is_the_product_in_file_order(tmp_path, sweep_file):
    plan = make_plan(sweep_file(tmp_path, GRID))
    got = [(r.scenario["controller"]["K_D"], r.scenario["controller"]["Gamma"], r.scenario["controller"]["lam"])
           for r in plan.runs]
    # adaptive.yaml: Gamma = 10; the last axis varies fastest
    assert got == [(k, g, lam) for k in (50.0, 100.0, 150.0) for g in (5.0, 20.0) for lam in (2.0, 4.0)]
    assert plan.input_columns == ("controller.K_D", "controller.Gamma:scale", "controller.lam")
    assert plan.runs[1].inputs == {"controller.K_D": 50.0, "controller.Gamma:scale": 0.5, "controller.lam": 4.0}
    assert [len(c.runs) for c in plan.chunks] == [5, 5, 2]
    assert all(r.scenario["simulation"]["t_final"] == 1.0 and "expect" not in r.scenario for r in plan.runs)


def test_a_default_of_the_schema_or_the_robot_can_vary(tmp_path, sweep_file):
    """plant.params.m2 and plant.q0 are not written in adaptive.yaml: the robot's and the schema's defaults."""
    text = GRID.split("grid:")[0] + "grid:\n  plant.params.m2: {scale: [1.0, 2.0]}\n  plant.q0: [[0.1, 0.2]]\n" \
        + "metrics: [max_abs_e_settled]\n"
    plan = make_plan(sweep_file(tmp_path, text))
    assert [r.scenario["plant"]["params"]["m2"] for r in plan.runs] == [2.5, 5.0]
    assert plan.runs[0].scenario["plant"]["q0"] == [0.1, 0.2]
    assert plan.input_columns == ("plant.params.m2:scale", "plant.q0[0]", "plant.q0[1]")
