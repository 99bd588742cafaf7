"""Sweeps that run, on a real distributed cluster started by the tests (2 worker processes on
loopback) and on the default local path: the same table for the same seed; statuses as rows;
--resume after an interruption (injected, and a SIGKILL) computes exactly the runs not written."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

MC = """
name: mc
base: {scenarios}/compare.yaml
overrides:
  simulation.t_final: 2.0
  events: [{type: payload, time: 1.0, mass: 1.0}]
controllers: [pid, mrac]
monte_carlo:
  seed: 11
  draws: 3
  vary:
    events[0].mass: {uniform: [0.5, 3.0]}
    plant.params.m2: {within_pct: 10}
metrics: [max_abs_e_settled, "joints[0].iae", base_parameters.relative_error]
chunk_runs: 2
"""


def _bits(frame: pd.DataFrame, columns) -> np.ndarray:
    return np.ascontiguousarray(frame[list(columns)].to_numpy(np.float64)).view(np.int64)


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cluster, sweep_file, cli):
    """The MC sweep run once on the test's cluster: (sweep file, output folder, table)."""
    folder = tmp_path_factory.mktemp("reference")
    path = sweep_file(folder, MC)
    code, out, err = cli(path, "--out", folder / "out", "--scheduler", cluster, "--no-progress")
    assert code == 0, err
    return path, folder / "out", pd.read_parquet(folder / "out" / "table.parquet")


def test_the_table_of_a_sweep(reference):
    _, out, table = reference
    inputs, metrics = ["events[0].mass", "plant.params.m2"], ["max_abs_e_settled", "joints[0].iae",
                                                               "base_parameters.relative_error"]
    assert list(table.columns) == ["run", "point", "controller", *inputs, *metrics, "status", "diverged_at", "reason"]
    assert table["run"].tolist() == list(range(6))
    assert table["controller"].tolist() == ["pid"] * 3 + ["mrac"] * 3
    assert (table["status"] == "ok").all()
    # PID has no theta_hat: that metric is NaN for it, a number for MRAC
    assert table.loc[table.controller == "pid", metrics[2]].isna().all()
    assert table.loc[table.controller == "mrac", metrics[2]].notna().all()
    csv = pd.read_csv(out / "table.csv", keep_default_na=False, na_values=[""])
    np.testing.assert_array_equal(_bits(csv, inputs + metrics[:2]), _bits(table, inputs + metrics[:2]))
    for name in ("distributions.png", "worst_run.png"):
        assert (out / "figures" / name).stat().st_size > 1000
    assert not (out / "figures" / "heatmap.png").exists()          # a Monte-Carlo sweep has no grid
    marker = json.loads((out / ".rrarm-run").read_text())
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {".rrarm-run"}
    assert on_disk <= set(marker["files"]), on_disk - set(marker["files"])


def test_local_cluster_and_cluster_give_the_same_table(reference, tmp_path, cli):
    """The default path (a LocalCluster of its own, here with 1 worker instead of 2) gives the
    test cluster's table bit for bit, inputs and metrics."""
    path, _, table = reference
    code, _, err = cli(path, "--out", tmp_path / "local", "--workers", "1", "--no-progress", "--no-figures")
    assert code == 0, err
    local = pd.read_parquet(tmp_path / "local" / "table.parquet")
    pd.testing.assert_frame_equal(local, table, check_exact=True)
    floats = [c for c in table.columns if table[c].dtype == np.float64]
    np.testing.assert_array_equal(_bits(local, floats), _bits(table, floats))


def test_a_run_equals_rrarm_sim_on_the_same_scenario(reference, tmp_path):
    """Row 3 (MRAC, draw 0) against metrics.json of rrarm-sim on that scenario written as a file."""
    import yaml

    from rrarm.cli.sim import main as sim_main
    from rrarm.sweep.plan import make_plan
    path, _, table = reference
    run = make_plan(path).runs[3]
    scenario = tmp_path / "one.yaml"
    scenario.write_text(yaml.safe_dump(run.scenario))
    assert sim_main([str(scenario), "--out", str(tmp_path / "sim"), "--no-figures", "--no-progress"]) == 0
    sim = json.loads((tmp_path / "sim" / "metrics.json").read_text())["controllers"]["controller"]
    row = table.iloc[3]
    assert row["max_abs_e_settled"] == sim["max_abs_e_settled"]
    assert row["joints[0].iae"] == sim["joints"][0]["iae"]
    assert row["base_parameters.relative_error"] == sim["base_parameters"]["relative_error"]


GRID = """
name: statuses
base: {scenarios}/adaptive.yaml
overrides: {simulation.t_final: 1.0}
grid:
  controller.K_D: [100.0, 1000.0]          # RK4 at dt = 1 ms is unstable with K_D = 1000
  simulation.output_dt: [0.01, 0.0035]     # not a multiple of dt: the scenario parser refuses it
metrics: [max_abs_e_settled]
"""


def test_refused_and_diverged_runs_are_rows(tmp_path, cluster, sweep_file, cli):
    out = tmp_path / "out"
    code, stdout, err = cli(sweep_file(tmp_path, GRID), "--out", out, "--scheduler", cluster, "--no-progress")
    assert code == 0, err
    table = pd.read_parquet(out / "table.parquet")
    assert table["status"].tolist() == ["ok", "refused", "diverged", "refused"]
    assert table["reason"][1].endswith("simulation: output_dt (0.0035) must be a multiple of dt (0.001)")
    assert "adaptive.yaml (run 1)" in table["reason"][1]
    assert 0 < table["diverged_at"][2] < 1.0 and "diverged" in table["reason"][2]
    assert table["max_abs_e_settled"][1:].isna().all() and table["max_abs_e_settled"][0] > 0
    assert table["diverged_at"][[0, 1, 3]].isna().all()
    assert (out / "figures" / "heatmap.png").stat().st_size > 1000
    assert "1 ok, 1 diverged, 2 refused" in stdout


def _wait_idle(address: str) -> None:
    """Until neither the scheduler nor a worker holds a task: chunks of a killed or interrupted
    client that were queued are released and those running (a worker cannot stop them) finish,
    so that every run id logged after this is the next sweep's."""
    from distributed import Client
    # Bounds generous enough for a loaded machine: they only stop a test that would hang.
    with Client(address, timeout=600) as c:
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            on_workers = c.run(lambda dask_worker: len(dask_worker.state.tasks))   # cancelled but running too
            if c.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) == 0 and not any(on_workers.values()):
                return
            time.sleep(0.05)
    raise AssertionError("the cluster stayed busy")


def _log(run_log) -> list:
    return [int(x) for x in run_log.read_text().split()]


def _written_runs(out) -> list:
    return sorted(r for p in (out / "chunks").glob("*.parquet") for r in pd.read_parquet(p)["run"])


def test_resume_after_an_interruption(reference, tmp_path, cluster, run_log, monkeypatch, cli):
    """KeyboardInterrupt injected right after the first chunk is written: exit 130, that chunk
    stays; --resume computes every other run once and none of the written ones, and the table is
    the uninterrupted one."""
    from rrarm.sweep.folder import SweepFolder
    path, _, table = reference
    out = tmp_path / "out"
    original = SweepFolder.write_chunk

    def write_then_interrupt(self, chunk, frame):
        original(self, chunk, frame)
        raise KeyboardInterrupt

    monkeypatch.setattr(SweepFolder, "write_chunk", write_then_interrupt)
    code, _, err = cli(path, "--out", out, "--scheduler", cluster, "--no-progress", "--no-figures")
    assert code == 130, err
    assert "interrupted (SIGINT); 1 of 3 chunks are in" in err
    assert not (out / "table.parquet").exists()
    written = _written_runs(out)
    assert len(written) == 2
    monkeypatch.setattr(SweepFolder, "write_chunk", original)
    _wait_idle(cluster)
    start = len(_log(run_log))
    code, _, err = cli(path, "--out", out, "--scheduler", cluster, "--no-progress", "--no-figures", "--resume")
    assert code == 0, err
    resumed = _log(run_log)[start:]
    assert sorted(resumed) == sorted(set(range(6)) - set(written)), (written, resumed)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "table.parquet"), table, check_exact=True)


def test_resume_after_sigkill(tmp_path, cluster, run_log, sweep_file, cli):
    """rrarm-sweep killed (SIGKILL, no cleanup) once a chunk is on disk; --resume finishes it, the
    killed process's written runs are not computed again, and the table is the uninterrupted one."""
    text = MC.replace("draws: 3", "draws: 30").replace("chunk_runs: 2", "chunk_runs: 1")
    path = sweep_file(tmp_path, text)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "rrarm.cli.sweep", str(path), "--scheduler", cluster, "--no-progress", "--no-figures"]
    proc = subprocess.Popen([*cmd, "--out", str(out)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 600          # only against a hang; the chunk is what is waited for
        while time.monotonic() < deadline:
            if (out / "chunks").is_dir() and any((out / "chunks").glob("*.parquet")) or proc.poll() is not None:
                break
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    written = _written_runs(out)
    assert 1 <= len(written) < 60, f"not killed mid-way: {len(written)} runs written"
    _wait_idle(cluster)
    start = len(_log(run_log))
    done = subprocess.run([*cmd, "--out", str(out), "--resume"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    resumed = _log(run_log)[start:]
    assert sorted(resumed) == sorted(set(range(60)) - set(written))
    code, _, err = cli(path, "--out", tmp_path / "clean", "--scheduler", cluster, "--no-progress", "--no-figures")
    assert code == 0, err
    pd.testing.assert_frame_equal(pd.read_parquet(out / "table.parquet"),
                                  pd.read_parquet(tmp_path / "clean" / "table.parquet"), check_exact=True)


def test_resume_of_another_plan_is_refused(reference, tmp_path, sweep_file, cli):
    path, out, _ = reference
    changed = sweep_file(tmp_path, MC.replace("seed: 11", "seed: 12"))
    before = sorted(p.name for p in (out / "chunks").iterdir())
    code, _, err = cli(changed, "--out", out, "--resume", "--scheduler", "tcp://127.0.0.1:1", "--no-progress")
    assert code == 2
    assert err.startswith(f"error: {changed}: --resume: ") and "another plan" in err, err
    assert sorted(p.name for p in (out / "chunks").iterdir()) == before
