"""rrarm-sim --check: exit 4 and one line on stderr per failed `expect:` bound (the file, the bound's key,
the controller of a compare scenario, the value measured, the bound), the outputs written; exit 0 when
every bound holds or cannot apply (its window starts after the run), and without --check."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from rrarm.cli.sim import EXIT_CHECK_FAILED, main

T_FINAL = 3.0


def scenario_file(tmp_path, paths, expect: dict, compare: bool = False):
    data = yaml.safe_load((paths.scenarios / "computed_torque.yaml").read_text())
    data["simulation"]["t_final"] = T_FINAL
    data["expect"] = expect
    if compare:
        ct = data.pop("controller")
        data["compare"] = {"stiff": ct, "soft": {**ct, "K_P": 200.0, "K_D": 30.0}}
    path = tmp_path / "ct.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run(capsys, *argv):
    code = main([*map(str, argv), "--no-figures", "--no-progress"])
    return code, capsys.readouterr().err.splitlines()


def failures(lines):
    return [line for line in lines if line.startswith("check failed:")]


def test_a_failed_bound_is_exit_4_and_one_line_naming_file_key_value_and_bound(tmp_path, paths, capsys):
    path = scenario_file(tmp_path, paths, {"max_abs_e_after": [1.0, 1.0e-12], "max_abs_tau_below": 1.0e6})
    out = tmp_path / "out"
    code, err = run(capsys, path, "--check", "--out", out)
    assert code == EXIT_CHECK_FAILED == 4
    [line] = failures(err)                                  # the torque bound holds: one line, the error's
    assert line.startswith(f"check failed: {path}: expect.max_abs_e_after: ")
    # The value is the run's, computed here from timeseries.csv, not taken from the report.
    frame = pd.read_csv(out / "timeseries.csv")
    after = frame["t"] >= 1.0
    measured = float(np.abs(frame.loc[after, ["e1", "e2"]].to_numpy()).max())
    assert line.endswith(f"= {measured:.3g}, bound 1e-12")
    # The outputs are written (they show why the bound failed), the marker lists them.
    assert (out / "metrics.json").is_file() and (out / ".rrarm-run").is_file()
    report = json.loads((out / "metrics.json").read_text())
    assert [c["ok"] for c in report["expect"]["controller"]] == [False, True]


def test_without_check_the_same_run_exits_0(tmp_path, paths, capsys):
    path = scenario_file(tmp_path, paths, {"max_abs_e_after": [1.0, 1.0e-12]})
    code, err = run(capsys, path, "--out", tmp_path / "out")
    assert code == 0 and not failures(err)


def test_bounds_that_hold_exit_0(tmp_path, paths, capsys):
    path = scenario_file(tmp_path, paths, {"max_abs_e_after": [2.0, 1.0e-3], "max_abs_tau_below": 1.0e6})
    code, err = run(capsys, path, "--check", "--out", tmp_path / "out")
    assert code == 0 and not failures(err)


def test_a_window_after_the_run_is_not_applicable_not_failed(tmp_path, paths, capsys):
    path = scenario_file(tmp_path, paths, {"max_abs_e_after": [T_FINAL + 5.0, 1.0e-12]})
    code, err = run(capsys, path, "--check", "--out", tmp_path / "out")
    assert code == 0 and not failures(err)


def test_a_compare_scenario_names_the_controller_and_its_own_block(tmp_path, paths, capsys):
    path = scenario_file(tmp_path, paths, {"max_abs_e_after": [1.0, 1.0], "controllers": {
        "soft": {"max_abs_e_after": [1.0, 1.0e-9]}}}, compare=True)
    code, err = run(capsys, path, "--check", "--out", tmp_path / "out")
    assert code == 4
    [line] = failures(err)
    assert f"{path}: expect.controllers.soft.max_abs_e_after [soft]: max |e| after 1 s = " in line


@pytest.mark.parametrize("flag", ["--help"])
def test_help_lists_exit_code_4(flag, capsys):
    with pytest.raises(SystemExit) as exc:
        main([flag])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "exit codes:" in text and "  4    --check" in text and "--check" in text.split("exit codes:")[0]
