"""Every file in scenarios/ is a regression test: it loads, runs on its `expect.horizon` (or its
t_final) and meets its `expect:` bounds.  Parametrized over the folder, so a new scenario file is a
new test."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.analysis.expect import check_expect
from rrarm.scenario.runner import run_scenario

SCENARIOS = sorted(p for p in (Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml")
                   if not p.name.startswith("sweep_"))      # sweep files are rrarm-sweep's


def test_the_paper_scenarios_are_there():
    names = {p.stem for p in SCENARIOS}
    assert {"pd", "computed_torque", "adaptive", "mrac", "pid", "hybrid", "compare", "payload"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_meets_its_expect_bounds(path):
    scenario = rrarm.load_scenario(path)
    horizon = scenario.expect.horizon or scenario.simulation.t_final
    short = scenario.with_horizon(horizon)
    assert short.simulation.t_final == horizon
    results = run_scenario(short)
    expected_labels = ["controller"] if scenario.controller is not None else list(scenario.compare)
    assert list(results) == expected_labels
    n_checks = 0
    for label, result in results.items():
        assert result.t[-1] == pytest.approx(horizon)
        assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.tau))
        checks = check_expect(scenario.expect.bounds_for(label), result)
        failed = [str(c) for c in checks if not c.ok]
        assert not failed, f"{path.name} [{label}]: {failed}"
        # a check that cannot be evaluated (nan: e.g. a window after the horizon) is not a pass
        assert all(math.isfinite(c.value) for c in checks), f"{path.name} [{label}]: {[str(c) for c in checks]}"
        n_checks += len(checks)
    assert n_checks >= 1, f"{path.name} has no expect bounds: it tests nothing"


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_events_fit_in_the_expect_horizon(path):
    """Events after the expect horizon are dropped by with_horizon: then the regression run would
    not test them.  Every event must happen inside the horizon that expect checks."""
    scenario = rrarm.load_scenario(path)
    horizon = scenario.expect.horizon or scenario.simulation.t_final
    assert all(ev.time <= horizon for ev in scenario.events)
    assert len(scenario.with_horizon(horizon).events) == len(scenario.events)
