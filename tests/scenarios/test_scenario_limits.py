"""rrarm.sim.limits, rrfiles.yaml12 and rrarm.model.spec_types through the Python API: the memory
budget of load_scenario(max_memory_mb=...) and simulate(), the step and time-scale limits of
simulate(), with_horizon, the memory a run holds, the YAML shape limits at their boundaries, and
the numbers that must stay accepted.  (The one-line messages of the CLI: test_bad_scenarios.py.)"""
from __future__ import annotations

import dataclasses
from pathlib import Path
import tracemalloc

import numpy as np
import pytest
import yaml

import rrarm
from rrarm.sim import limits
from rrarm.control import PD
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Circle, ForceProfile, ForceSine, Pulse, PulseTrains, Setpoint, Sinusoid
from rrarm.scenario.schema import parse_scenario
from rrarm.sim.simulate import ParameterEvent, SimulationDiverged, simulate
from rrfiles.yaml12 import YAMLRefused, load_yaml

ROOT = Path(__file__).resolve().parents[2]
BASE = {"name": "lim", "reference": {"type": "sinusoid"}, "controller": {"type": "computed_torque"},
        "simulation": {"t_final": 20.0}}
PLANT, LAW, HOLD = ArmPlant(q0=(0.1, 0.0)), PD(100 * np.eye(2), 20 * np.eye(2), True), Setpoint((0.0, 0.0))


def write(tmp_path, data, name="s.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if isinstance(data, dict) else data)
    return path


# -- the memory budget of a scenario ------------------------------------------------------------------
def test_load_scenario_takes_a_memory_budget(tmp_path):
    """20 s at 100 Hz of computed torque: 2001 samples x 24 values = 0.37 MB, x 8 with the run's
    outputs (RUN_MEMORY_FACTOR) = 2.93 MB."""
    path = write(tmp_path, BASE)
    assert rrarm.load_scenario(path).max_memory_mb == limits.MAX_MEMORY_MB == 2048
    assert limits.RUN_MEMORY_FACTOR == 8
    with pytest.raises(rrarm.ScenarioError, match=r"simulation\.t_final: storing 2001 samples x 24 values "
                                                  r"needs 2\.93 MB with the run's outputs \(x 8, "
                                                  r"rrarm\.sim\.limits\.RUN_MEMORY_FACTOR\), over the memory budget "
                                                  r"of 1 MB.*--max-memory MB"):
        rrarm.load_scenario(path, max_memory_mb=1.0)
    assert rrarm.load_scenario(path, max_memory_mb=3.0).max_memory_mb == 3.0


def test_compare_adds_up_its_controllers(tmp_path):
    data = {**BASE, "controller": None, "compare": {"a": {"type": "computed_torque"}, "b": {"type": "adaptive"}}}
    del data["controller"]
    path = write(tmp_path, data)
    with pytest.raises(rrarm.ScenarioError, match=r"x 57 values \(2 controllers\)"):
        rrarm.load_scenario(path, max_memory_mb=4.0)


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "100", True, [1]])
def test_bad_memory_budget_is_named(tmp_path, bad):
    path = write(tmp_path, BASE)
    with pytest.raises(rrarm.ScenarioError, match=rf"^{path}: max_memory_mb: must be a positive number"):
        rrarm.load_scenario(path, max_memory_mb=bad)


def test_a_longer_horizon_is_checked_too(tmp_path):
    """The CLI's --t-final goes through with_horizon: the limits of the file apply."""
    path = write(tmp_path, BASE)
    scenario = rrarm.load_scenario(path, max_memory_mb=4.0)
    assert scenario.with_horizon(10.0).max_memory_mb == 4.0          # shorter: kept, not re-checked
    with pytest.raises(rrarm.ScenarioError, match=rf"^{path}: simulation\.t_final: storing .* budget of 4 MB"):
        scenario.with_horizon(100.0)
    with pytest.raises(rrarm.ScenarioError, match=r"simulation\.t_final: .* RK4 steps"):
        rrarm.load_scenario(path).with_horizon(1.0e7)


def test_the_runner_passes_the_budget_to_simulate(tmp_path, monkeypatch):
    import rrarm.scenario.runner
    seen = []
    monkeypatch.setattr(rrarm.scenario.runner, "simulate_loop", lambda *a, **kw: seen.append(kw["max_memory_mb"]))
    rrarm.scenario.runner.run_scenario(rrarm.load_scenario(write(tmp_path, BASE), max_memory_mb=3.0))
    assert seen == [3.0]


def test_shipped_scenarios_are_far_inside_the_limits(paths):
    for path in sorted(p for p in paths.scenarios.glob("*.yaml") if not p.name.startswith("sweep_")):
        scenario = rrarm.load_scenario(path, max_memory_mb=limits.MAX_MEMORY_MB / 5)
        sim = scenario.simulation
        assert sim.t_final / sim.dt * len(scenario.controllers_spec()) < limits.MAX_RK4_STEPS / 100, path.name


# -- simulate(): the same limits, naming its arguments ---------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"t_final": 1.0e9}, r"^t_final: .* 1e\+12 RK4 steps, over the limit"),
    ({"t_final": 1.0, "dt": 1.0e-12}, r"^dt: .* RK4 steps"),
    ({"t_final": 1.0e6, "dt": 0.01, "output_dt": 0.01}, r"^t_final: storing 1e\+08 samples .* raise max_memory_mb"),
    ({"t_final": 1.0, "max_memory_mb": 1e-4}, r"^t_final: storing 101 samples"),
    ({"t_final": 1.0, "max_memory_mb": -1}, r"^max_memory_mb: must be a positive number"),
    ({"t_final": float("inf")}, r"must be finite numbers"),
])
def test_simulate_refuses_up_front(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(PLANT, LAW, HOLD, **kwargs)


@pytest.mark.parametrize("reference, field", [
    (PulseTrains(Pulse(period=1e-8, width=5e-9), Pulse()), "reference.r1.period"),
    (PulseTrains(Pulse(), Pulse(period=10.0, width=0.005)), "reference.r2.width"),
    (Sinusoid(omega=(1.0, 1.0e4)), "reference.omega"),
    (Circle(period=-1e-4), "reference.period"),
    (ForceProfile(0.0, (ForceSine(0.0, 1.0, 1.0, 0.001),)), "reference.segments.0.period"),
], ids=["pulse_period", "pulse_width", "omega", "circle", "force_sine"])
def test_reference_time_scales_need_20_steps(reference, field):
    with pytest.raises(limits.LimitExceeded, match=rf"^{field}: .* fewer than 20") as info:
        limits.check_reference(reference, 1e-3, 10.0)
    assert info.value.field == field
    limits.check_reference(reference, 1e-11, 1e-6)         # fine with a small enough dt


def test_simulate_checks_the_reference():
    with pytest.raises(ValueError, match=r"^reference\.omega: period \(2 pi / omega\)"):
        simulate(PLANT, LAW, Sinusoid(omega=(1.0e4, 1.0)), t_final=1.0)


def test_pulse_switch_count_bounds_the_list():
    for pulse, t_final in [(Pulse(), 400.0), (Pulse(period=0.3, width=0.1, delay=0.05), 7.0),
                           (Pulse(delay=500.0), 400.0), (Pulse(period=2.0, width=1.0), 4.0)]:
        assert len(pulse.switch_times(t_final)) <= pulse.switch_count(t_final) <= len(pulse.switch_times(t_final)) + 2


# -- what a run holds ------------------------------------------------------------------------------------
def _owned_bytes(result) -> int:
    total = 0
    for f in dataclasses.fields(result):
        v = getattr(result, f.name)
        for a in (v.values() if isinstance(v, dict) else [v]):
            if isinstance(a, np.ndarray):
                total += a.nbytes
    return total


def test_a_run_holds_its_result_and_one_chunk():
    """Peak traced memory of a 200 s run (20001 samples) is the result's arrays and a chunk: the
    whole z (20001 x 16 values) is never held beside them."""
    simulate(PLANT, LAW, HOLD, t_final=5.0)                 # the same loop (chunks of 500) compiled once
    tracemalloc.start()
    try:
        result = simulate(PLANT, LAW, HOLD, t_final=200.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    stored = _owned_bytes(result)
    assert result.t.shape == (20001,) and stored >= 20001 * 24 * 8
    assert peak < 1.1 * stored + 512 * 1024, (peak, stored)


def test_chunks_partial_blocks_and_events_give_the_same_run():
    """Blocks of 500 and of 7 samples, with events at samples that split blocks: the same numbers."""
    events = (ParameterEvent(0.37, tuple(PLANT.params.with_payload(1.0).vector()), "a"),
              ParameterEvent(1.01, tuple(PLANT.params.with_payload(1.0).with_payload(0.5).vector()), "b"))
    runs = [simulate(PLANT, LAW, HOLD, t_final=2.0, events=events, samples_per_chunk=m) for m in (500, 7)]
    for a, b in zip(*(dataclasses.astuple(r) for r in runs)):
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
    r = runs[0]
    assert r.t.shape == (201,) and r.t[-1] == pytest.approx(2.0)
    assert np.all(r.p[:37] == PLANT.params.vector()) and np.all(r.p[37] == events[0].p) and np.all(r.p[101:] == events[1].p)


def test_a_diverging_compare_names_the_controller(tmp_path):
    data = {**BASE, "reference": {"type": "setpoint", "q_d": [0.5, -0.3]},
            "compare": {"steady": {"type": "computed_torque"}, "wild": {"type": "pd", "K_P": 100, "K_D": -1.0e4}}}
    del data["controller"]
    with pytest.raises(SimulationDiverged, match=r"^compare\.wild: simulation diverged at t = ") as info:
        rrarm.simulate(rrarm.load_scenario(write(tmp_path, data)))
    assert info.value.where == "compare.wild" and info.value.time > 0


# -- numbers that are numbers ---------------------------------------------------------------------------
def test_ints_and_numpy_numbers_are_numbers():
    data = {**BASE, "controller": {"type": "pd", "K_P": 100, "K_D": [np.float32(20), np.int64(30)],
                                   "gravity_compensation": np.bool_(True)},
            "reference": {"type": "setpoint", "q_d": [np.int64(0), 1]}, "simulation": {"t_final": 20}}
    s = parse_scenario(data)
    assert s.controller.K_P == 100.0 and isinstance(s.controller.K_P, float)
    assert s.controller.K_D == [20.0, 30.0] and s.reference.q_d == (0.0, 1.0)
    assert s.controller.gravity_compensation is True and s.simulation.t_final == 20.0


# -- the YAML shape limits at their boundaries ------------------------------------------------------------
def test_nesting_up_to_the_limit_loads():
    assert load_yaml("a: " + "[" * (limits.MAX_DEPTH - 1) + "1" + "]" * (limits.MAX_DEPTH - 1))
    with pytest.raises(YAMLRefused, match="nested deeper than 20"):
        load_yaml("a: " + "[" * limits.MAX_DEPTH + "1" + "]" * limits.MAX_DEPTH)


def test_entries_up_to_the_limit_load():
    assert len(load_yaml("[" + ", ".join(["0"] * limits.MAX_ENTRIES) + "]")) == limits.MAX_ENTRIES
    with pytest.raises(YAMLRefused, match="more than 10000 entries"):
        load_yaml("{" + ", ".join(f"k{i}: 0" for i in range(limits.MAX_ENTRIES + 1)) + "}")


def test_aliases_and_merge_keys_still_work():
    data = load_yaml("base: &b {K_P: 100, K_D: 20}\npd:\n  <<: *b\n  K_D: 30\nsame: *b\n")
    assert data["pd"] == {"K_P": 100, "K_D": 30} and data["same"] is data["base"]


# -- counts that grow the compiled graph or the number of runs ----------------------------------------
def _counted(tmp_path, name, change):
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    change(data)
    data.pop("expect", None)
    path = tmp_path / f"{name}_many.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_too_many_compare_controllers(tmp_path):
    def change(data):
        data["compare"] = {f"c{i}": dict(data["compare"]["mrac"]) for i in range(limits.MAX_CONTROLLERS + 1)}
    path = _counted(tmp_path, "compare", change)
    with pytest.raises(rrarm.ScenarioError, match=rf"compare: {limits.MAX_CONTROLLERS + 1} controllers, over the limit"):
        rrarm.load_scenario(path)


def test_too_many_payload_events(tmp_path):
    def change(data):
        data["simulation"]["t_final"] = 400.0
        data["events"] = [{"type": "payload", "time": 1.0 + 0.01 * i, "mass": 0.001}
                          for i in range(limits.MAX_EVENTS + 1)]
    path = _counted(tmp_path, "payload", change)
    with pytest.raises(rrarm.ScenarioError, match=rf"events: {limits.MAX_EVENTS + 1} events, over the limit"):
        rrarm.load_scenario(path)


def test_too_many_force_segments(tmp_path):
    def change(data):
        data["reference"]["segments"] = [{"type": "step", "time": 0.01 * (i + 1), "value": float(i % 3)}
                                         for i in range(limits.MAX_FORCE_SEGMENTS + 1)]
    path = _counted(tmp_path, "force", change)
    with pytest.raises(rrarm.ScenarioError, match=r"reference.segments: .* segments, over the limit"):
        rrarm.load_scenario(path)


def test_the_scenario_budget_counts_the_outputs_beside_the_samples(tmp_path):
    """A run whose stored samples alone fit in the budget but whose outputs (x RUN_MEMORY_FACTOR)
    do not is refused, naming the factor."""
    path = write(tmp_path, BASE)
    scenario = rrarm.load_scenario(path)
    from rrarm.sim.limits import megabytes, stored_columns
    rows = round(scenario.simulation.t_final / scenario.simulation.output_dt) + 1
    cols = stored_columns(scenario.build_plant(), scenario.build_controllers()["controller"], scenario.reference.build())
    stored = megabytes(rows, cols)
    budget = stored * (limits.RUN_MEMORY_FACTOR / 2)
    with pytest.raises(rrarm.ScenarioError, match="RUN_MEMORY_FACTOR"):
        rrarm.load_scenario(path, max_memory_mb=budget)
    rrarm.load_scenario(path, max_memory_mb=stored * limits.RUN_MEMORY_FACTOR * 1.01)
