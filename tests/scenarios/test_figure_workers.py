"""rrarm-sim's figures drawn by a worker forked before the run and its helpers
(rrarm.analysis.figure_workers): the PNGs are pixel for pixel the ones drawn in-process from the
same results (the results cross a pickle and the plant is rebuilt in the worker: force_wall's wall
line depends on it), every figure is drawn by the worker and its helpers when they all work, one
that fails leaves its figure to the parent, and a run that does not get to its figures (diverged,
a signal) leaves no worker and no file."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rrarm.analysis.figure_workers import FigureWorkers
from rrarm.analysis.report import _figure_jobs
from rrarm.scenario.runner import run_scenario
from rrarm.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[2]
T_FINAL = "0.5"

# rrarm-sim's main() in a fresh process (the worker is only forked from a process without threads,
# which a pytest process need not be), with plots.write_built appending the pid of the process
# that draws each figure to LOG; a worker (not the command's process) raises on the figure FAIL.
# DIVERGE: the run diverges at once, and the worker's pid goes to LOG.
PROBE = r"""
import os, sys
import rrarm.analysis.plots as plots
from rrarm.analysis.figure_workers import FigureWorkers
from rrarm.cli.sim import main
scenario, out, log, fail, diverge, t_final = sys.argv[1:7]
original, parent = plots.write_built, os.getpid()

def write(job):
    if job[0].name == fail and os.getpid() != parent:
        raise RuntimeError("a worker that fails")
    original(job)
    with open(log, "a") as fh:
        fh.write(f"{job[0].name} {os.getpid()}\n")
plots.write_built = write
if diverge == "yes":
    import rrarm.scenario.runner
    from rrarm.sim.simulate import SimulationDiverged
    real_start = FigureWorkers.start

    def start(*a, **k):
        workers = real_start(*a, **k)
        with open(log, "a") as fh:
            fh.write(f"worker {workers.pid}\n")
        return workers

    def diverged(*a, **k):
        raise SimulationDiverged(0.05, "state is NaN/Inf")
    FigureWorkers.start = start
    rrarm.scenario.runner.run_scenario = diverged
print("parent", parent)
sys.exit(main([scenario, "--t-final", t_final, "--out", out, "--no-progress"]))
"""


def run_probe(tmp_path: Path, name: str, fail: str = "-", diverge: bool = False):
    """(exit code, {figure or 'worker': pid}, the command's pid, stderr) of rrarm-sim run by PROBE."""
    log = tmp_path / "writers.txt"
    log.touch()
    proc = subprocess.run([sys.executable, "-c", PROBE, str(ROOT / "scenarios" / f"{name}.yaml"), str(tmp_path / "run"),
                           str(log), fail, "yes" if diverge else "no", T_FINAL],
                          capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert proc.stdout.startswith("parent "), proc.stderr
    parent = int(proc.stdout.split()[1])
    drawn = {k: int(v) for k, v in (line.split() for line in log.read_text().splitlines())}
    log.unlink()
    return proc.returncode, drawn, parent, proc.stderr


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


def gone(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


@pytest.mark.parametrize("name", ["pd", "force_wall"])
def test_workers_draw_what_the_process_itself_draws(name, tmp_path):
    code, drawn, parent, err = run_probe(tmp_path, name)
    assert code == 0, err
    assert drawn and parent not in drawn.values()                # all by the worker and its helper
    expected = in_process(name, tmp_path / "here")
    got = {p.name: pixels(p) for p in sorted((tmp_path / "run").glob("*.png"))}
    assert sorted(got) == sorted(expected) == sorted(drawn)
    for png, image in expected.items():
        assert got[png].shape == image.shape and np.array_equal(got[png], image), png


def test_a_failing_worker_leaves_its_figure_to_the_parent(tmp_path):
    code, drawn, parent, err = run_probe(tmp_path, "pd", fail="torques.png")
    assert code == 0, err
    assert drawn["torques.png"] == parent
    assert {p.name for p in (tmp_path / "run").glob("*.png")} == set(drawn) and len(drawn) >= 3
    assert {pid for name, pid in drawn.items() if name != "torques.png"} - {parent}   # the others by workers


@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc")
def test_a_diverged_run_leaves_no_worker_and_no_file(tmp_path):
    code, drawn, parent, err = run_probe(tmp_path, "pd", diverge=True)
    assert code == 3, err
    assert set(drawn) == {"worker"} and drawn["worker"] != parent  # forked, and no figure drawn
    assert processes_naming(str(tmp_path / "run")) == []         # killed and reaped before the exit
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


@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc")
def test_a_signal_while_the_figures_are_drawn_leaves_no_worker_and_no_file(tmp_path):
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
