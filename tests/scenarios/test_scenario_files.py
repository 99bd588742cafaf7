"""Every file in scenarios/ is a regression test: it loads, runs on its `expect.horizon` (or its
t_final) and meets its `expect:` bounds -- checked the way a user checks it, `rrarm-sim --check`
(exit 4 and one line per failed bound otherwise).  Parametrized over the folder, so a new scenario
file is a new test."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rrarm
from rrarm.cli.sim import main

SCENARIOS = sorted(p for p in (Path(__file__).resolve().parents[2] / "scenarios").glob("*.yaml")
                   if not p.name.startswith("sweep_"))      # sweep files are rrarm-sweep's


def test_the_paper_scenarios_are_there():
    names = {p.stem for p in SCENARIOS}
    assert {"pd", "computed_torque", "adaptive", "mrac", "pid", "hybrid", "compare", "payload"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_meets_its_expect_bounds(path, tmp_path, capsys):
    scenario = rrarm.load_scenario(path)
    horizon = scenario.expect.horizon or scenario.simulation.t_final
    assert scenario.with_horizon(horizon).simulation.t_final == horizon
    out = tmp_path / "run"
    code = main([str(path), "--check", "--no-figures", "--no-progress", "--t-final", repr(horizon), "--out", str(out)])
    failed = [line for line in capsys.readouterr().err.splitlines() if line.startswith("check failed:")]
    assert code == 0 and not failed, f"exit {code}: {failed}"
    report = json.loads((out / "metrics.json").read_text())
    expected_labels = ["controller"] if scenario.controller is not None else list(scenario.compare)
    assert list(report["expect"]) == expected_labels
    frame = pd.read_csv(out / "timeseries.csv")
    assert frame["t"].iloc[-1] == pytest.approx(horizon)
    kinds = [c for c in frame.columns if c.split(".")[-1].rstrip("0123456789") in ("q", "tau")]
    assert kinds and np.all(np.isfinite(frame[kinds].to_numpy()))
    n_checks = 0
    for label, checks in report["expect"].items():
        # a check that cannot be evaluated (nan: e.g. a window after the horizon) is not a pass
        assert all(c["ok"] is True and c["value"] is not None and math.isfinite(c["value"]) for c in checks), \
            f"{path.name} [{label}]: {checks}"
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
