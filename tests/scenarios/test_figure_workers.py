"""rrarm-sim's figures drawn by a worker forked before the run and its helpers
(rrarm.analysis.figure_workers): the PNGs are pixel for pixel the ones drawn in-process from the
same results (the results cross a pickle and the plant is rebuilt in the worker: force_wall's wall
line depends on it), every figure is drawn by the worker and its helpers when they all work, one
that fails leaves its figure to the parent, and a run that does not get to its figures (diverged)
leaves no worker and no file."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rrarm.analysis.plots as plots
from rrarm.analysis.figure_workers import FigureWorkers
from rrarm.analysis.report import _figure_jobs
from rrarm.cli.sim import main
from rrarm.scenario.runner import run_scenario
from rrarm.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[2]
T_FINAL = "0.5"


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def in_process(name: str, folder: Path) -> dict[str, np.ndarray]:
    """The figures of the same run, drawn here one after the other (no worker, no pickle)."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml").with_horizon(float(T_FINAL))
    folder.mkdir()
    jobs, write = _figure_jobs(run_scenario(scenario), folder)
    for job in jobs:
        write(job)
    return {p.name: pixels(p) for p in sorted(folder.glob("*.png"))}


def recording_writers(monkeypatch, log: Path, fail: str | None = None):
    """plots.write_built, with the pid of the process that draws each figure appended to log; a
    worker (not this process) raises on the figure named `fail`."""
    original, parent = plots.write_built, os.getpid()

    def write(job):
        path = job[0]
        if path.name == fail and os.getpid() != parent:
            raise RuntimeError("a worker that fails")
        original(job)
        with open(log, "a") as fh:
            fh.write(f"{path.name} {os.getpid()}\n")
    monkeypatch.setattr(plots, "write_built", write)


def writers(log: Path) -> dict[str, int]:
    return {name: int(pid) for name, pid in (line.split() for line in log.read_text().splitlines())}


@pytest.mark.parametrize("name", ["pd", "force_wall"])
def test_workers_draw_what_the_process_itself_draws(name, tmp_path, monkeypatch, capsys):
    log = tmp_path / "writers.txt"
    recording_writers(monkeypatch, log)
    out = tmp_path / "run"
    assert main([str(ROOT / "scenarios" / f"{name}.yaml"), "--t-final", T_FINAL, "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    drawn = writers(log)
    assert drawn and os.getpid() not in drawn.values()          # all by workers
    monkeypatch.undo()
    expected = in_process(name, tmp_path / "here")
    got = {p.name: pixels(p) for p in sorted(out.glob("*.png"))}
    assert sorted(got) == sorted(expected) == sorted(drawn)
    for png, image in expected.items():
        assert got[png].shape == image.shape and np.array_equal(got[png], image), png


def test_a_failing_worker_leaves_its_figure_to_the_parent(tmp_path, monkeypatch, capsys):
    log = tmp_path / "writers.txt"
    recording_writers(monkeypatch, log, fail="torques.png")
    out = tmp_path / "run"
    assert main([str(ROOT / "scenarios" / "pd.yaml"), "--t-final", T_FINAL, "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    drawn = writers(log)
    assert drawn["torques.png"] == os.getpid()
    assert {p.name for p in out.glob("*.png")} == set(drawn) and len(drawn) >= 3
    assert {pid for name, pid in drawn.items() if name != "torques.png"} - {os.getpid()}   # the others by workers


def gone(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def test_a_diverged_run_leaves_no_worker_and_no_file(tmp_path, monkeypatch, capsys):
    from rrarm.sim.simulate import SimulationDiverged
    started = []
    real_start = FigureWorkers.start

    def start(*a, **k):
        workers = real_start(*a, **k)
        started.append(workers.pid)
        return workers

    def diverge(*a, **k):
        raise SimulationDiverged(0.05, "state is NaN/Inf")
    monkeypatch.setattr(FigureWorkers, "start", start)
    monkeypatch.setattr("rrarm.scenario.runner.run_scenario", diverge)
    out = tmp_path / "run"
    assert main([str(ROOT / "scenarios" / "pd.yaml"), "--t-final", T_FINAL, "--out", str(out), "--no-progress"]) == 3
    capsys.readouterr()
    assert len(started) == 1 and started[0] is not None
    assert gone(started[0])                                      # killed and reaped by stop()
    assert list(tmp_path.iterdir()) == []


def test_stop_kills_the_worker_before_it_draws(tmp_path):
    scenario = load_scenario(ROOT / "scenarios" / "pd.yaml")
    workers = FigureWorkers(scenario, tmp_path, workers=2)
    pid = workers.pid
    assert pid is not None and not gone(pid)                     # waiting for results
    assert os.getpgid(pid) == pid                                # its own group, killed as one
    workers.stop()
    assert gone(pid) and workers.pid is None
    workers.stop()                                               # a second stop is harmless
    assert list(tmp_path.iterdir()) == []


def processes_naming(text: str) -> list[int]:
    """The pids whose command line contains text (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if text in (entry / "cmdline").read_bytes().decode(errors="replace"):
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc")
def test_a_signal_while_the_figures_are_drawn_leaves_no_worker_and_no_file(tmp_path):
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "r"
    rrarm_sim = Path(sys.executable).with_name("rrarm-sim")
    proc = subprocess.Popen([str(rrarm_sim), str(ROOT / "scenarios" / "mrac.yaml"), "--out", str(out), "--no-progress"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGTERM, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 600
        while not list(tmp_path.glob(".r.*/run/*.png")):           # a figure written: the worker is drawing
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.01)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 143, err
    deadline = time.monotonic() + 10                               # SIGKILL is delivered, not awaited
    while processes_naming(str(out)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert processes_naming(str(out)) == []                        # the worker and its helper are gone
    assert list(tmp_path.iterdir()) == []
