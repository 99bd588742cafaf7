"""rrarm-sim end to end (docs/design.md §4), in a temporary folder: the files it writes, their columns,
a rerun replacing the folder, --schema, a compare scenario, python -m rrarm.  What it refuses to
overwrite, signals, locking and write errors: test_cli_safety.py."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import rrarm
from rrarm.cli.sim import main

ARM_COLUMNS = ["q1", "q2", "qd1", "qd2", "q_d1", "q_d2", "e1", "e2", "tau1", "tau2"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run(capsys, *argv):
    code = main([*map(str, argv), "--no-progress"])
    return code, capsys.readouterr()


def pngs(folder):
    return sorted(p for p in folder.iterdir() if p.suffix == ".png")


def leftovers(folder):
    """Temporary or old folders next to the output folder (the CLI writes into .NAME.* first)."""
    return [p.name for p in folder.parent.iterdir() if p.name.startswith(".")]


@pytest.fixture(scope="module")
def ct_run(tmp_path_factory, paths):
    """rrarm-sim scenarios/computed_torque.yaml --out tmp/x --t-final 2, run once for the module."""
    out = tmp_path_factory.mktemp("cli") / "x"
    code = main([str(paths.scenarios / "computed_torque.yaml"), "--out", str(out), "--t-final", "2", "--no-progress"])
    return code, out


def test_computed_torque_run_exits_0_and_writes_the_three_kinds_of_output(ct_run):
    code, out = ct_run
    assert code == 0
    assert (out / "timeseries.csv").is_file() and (out / "metrics.json").is_file()
    figures = pngs(out)
    assert figures, f"no PNG in {sorted(p.name for p in out.iterdir())}"
    for fig in figures:
        data = fig.read_bytes()
        assert len(data) > 1000 and data.startswith(PNG_MAGIC), fig.name
    assert not leftovers(out)


def test_timeseries_columns_and_values(ct_run, paths):
    _, out = ct_run
    frame = pd.read_csv(out / "timeseries.csv")
    assert frame.columns[0] == "t"
    assert set(ARM_COLUMNS) <= set(frame.columns)
    assert not any(c.startswith("theta_hat") for c in frame.columns)   # computed torque has no estimates
    # the horizon was overridden: 2 s at 10 ms
    assert len(frame) == 201 and frame["t"].iloc[-1] == pytest.approx(2.0)
    # the columns are what their names say: e = q - q_d, and the numbers are those of the API
    assert np.allclose(frame["e1"], frame["q1"] - frame["q_d1"], atol=1e-9)
    scenario = rrarm.load_scenario(paths.scenarios / "computed_torque.yaml").with_horizon(2.0)
    result = rrarm.simulate(scenario)
    assert np.allclose(frame[["q1", "q2"]].to_numpy(), result.q, rtol=1e-8, atol=1e-12)
    assert np.allclose(frame[["tau1", "tau2"]].to_numpy(), result.tau, rtol=1e-8, atol=1e-9)
    assert frame["q_d1"].to_numpy() == pytest.approx(0.4 * np.sin(0.4 * np.pi * frame["t"].to_numpy()), abs=1e-9)


def test_metrics_json_is_valid_json_about_this_run(ct_run):
    _, out = ct_run
    text = (out / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text          # strict JSON
    report = json.loads(text)
    assert isinstance(report, dict) and report
    assert report.get("scenario") == "computed_torque"
    assert "controller" in report.get("controllers", {})


def test_rerun_replaces_the_folder_cleanly(tmp_path, capsys, paths):
    """A rerun replaces the earlier run's folder, figures included (a file the user put there
    makes it refuse instead: test_cli_safety.py)."""
    out = tmp_path / "x"
    scenario = paths.scenarios / "computed_torque.yaml"
    code, _ = run(capsys, scenario, "--out", out, "--t-final", "0.5")
    assert code == 0
    assert pngs(out)
    first = pd.read_csv(out / "timeseries.csv")
    code, captured = run(capsys, scenario, "--out", out, "--t-final", "0.3", "--no-figures")
    assert code == 0, captured.err
    assert not pngs(out), "the old folder's files survive the rerun"
    second = pd.read_csv(out / "timeseries.csv")
    assert len(first) == 51 and len(second) == 31
    assert json.loads((out / ".rrarm-run").read_text())["files"] == ["metrics.json", "timeseries.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x"], "temporary, old or lock files left behind"


def test_adaptive_run_has_theta_hat_columns(tmp_path, capsys, paths):
    out = tmp_path / "ad"
    code, captured = run(capsys, paths.scenarios / "adaptive.yaml", "--out", out, "--t-final", "2")
    assert code == 0, captured.err
    frame = pd.read_csv(out / "timeseries.csv")
    assert frame.columns[0] == "t"
    assert set(ARM_COLUMNS + [f"theta_hat{i}" for i in range(1, 10)]) <= set(frame.columns)
    assert "theta_hat10" not in frame.columns
    assert frame["theta_hat1"].iloc[0] == 0.0 and frame["theta_hat1"].iloc[-1] != 0.0
    assert len(pngs(out)) >= 4                      # errors, angles, torques, + estimates


def test_horizon_of_exactly_100_samples_runs(tmp_path, capsys, paths):
    """--t-final 1 (100 samples of 10 ms) is as ordinary a horizon as 2."""
    out = tmp_path / "one"
    code, captured = run(capsys, paths.scenarios / "computed_torque.yaml", "--out", out, "--t-final", "1",
                         "--no-figures")
    assert code == 0, captured.err[-800:]
    assert len(pd.read_csv(out / "timeseries.csv")) == 101


def test_schema_is_json_schema_of_the_scenario(capsys):
    code = main(["--schema"])
    captured = capsys.readouterr()
    assert code == 0
    schema = json.loads(captured.out)
    assert "controller" in schema["properties"]
    assert {"simulation", "reference"} <= set(schema.get("required", []))
    text = json.dumps(schema)
    for tag in ("computed_torque", "adaptive", "mrac", "pid", "hybrid"):
        assert tag in text


def test_compare_scenario_prefixes_columns_by_controller(tmp_path, capsys, paths):
    out = tmp_path / "cmp"
    code, captured = run(capsys, paths.scenarios / "compare.yaml", "--out", out, "--t-final", "2")
    assert code == 0, captured.err
    frame = pd.read_csv(out / "timeseries.csv")
    assert frame.columns[0] == "t" and list(frame.columns).count("t") == 1
    for label in ("pid", "mrac", "hybrid"):
        assert {f"{label}.{c}" for c in ARM_COLUMNS} <= set(frame.columns), label
    assert "mrac.theta_hat1" in frame.columns and "pid.theta_hat1" not in frame.columns
    assert not any(c in frame.columns for c in ARM_COLUMNS), "unprefixed columns in a compare run"
    report = json.loads((out / "metrics.json").read_text())
    assert set(report["controllers"]) == {"pid", "mrac", "hybrid"}
    figures = [p.name for p in pngs(out)]
    assert any(n.startswith("pid_") for n in figures) and any(n.startswith("mrac_") for n in figures), figures
    # the reference model's output is the same desired trajectory for all three
    assert np.allclose(frame["pid.q_d1"], frame["mrac.q_d1"]) and np.allclose(frame["pid.q_d1"], frame["hybrid.q_d1"])


def test_stdout_summary_names_the_output_folder(tmp_path, capsys, paths):
    out = tmp_path / "s"
    code, captured = run(capsys, paths.scenarios / "pd.yaml", "--out", out, "--t-final", "0.5", "--no-figures")
    assert code == 0
    assert str(out) in captured.out
    assert captured.err == ""


def test_python_dash_m_rrarm_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rrarm"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=600, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert "theta" in proc.stdout and "Traceback" not in proc.stderr


def test_console_script_runs_a_scenario(tmp_path, paths):
    from pathlib import Path
    exe = Path(sys.executable).with_name("rrarm-sim")
    out = tmp_path / "cs"
    proc = subprocess.run([str(exe), str(paths.scenarios / "pd.yaml"), "--out", str(out), "--t-final", "0.5",
                           "--no-figures"], capture_output=True, text=True, cwd=tmp_path, timeout=600,
                          stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert (out / "timeseries.csv").is_file() and (out / "metrics.json").is_file()
