"""The first command a user types: ``rrarm-sim scenarios/mrac.yaml`` (MRAC on the RR arm, 400 s) with and
without figures, against ``python -c pass``, ``python -c "import casadi"`` and ``python -c "import
rrarm"``: fresh processes, the commands in turn (repetition r of every command before r + 1 of any),
medians.  Two clocks: wall time, what the user waits for; and the CPU time of the process tree (user +
sys, forked children included), which a shared machine's load stretches much less than the wall.

Every command runs once unmeasured first (bytecode caches written, the closed loop compiled, files in
the page cache), with PYTHONDONTWRITEBYTECODE removed from its environment: a user's Python writes
its .pyc files, and a command that compiled its modules from source each time would measure the
compiler.  Then where the time goes: timers around the phases of rrarm.cli.sim.main in fresh
processes (_phases_main).
"""
from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, fmt_ratio, fmt_s, markdown_table, met

ORDER = 35
SCENARIO = "scenarios/mrac.yaml"
TARGET_NO_FIGURES = 3.0          # rrarm-sim --no-figures at most 3x python -c "import casadi"
TARGET_FIGURES_S = 1.0           # all figures at most 1.0 s on top of --no-figures
BASE = {"python -c pass": ["-c", "pass"], 'python -c "import casadi"': ["-c", "import casadi"],
        'python -c "import rrarm"': ["-c", "import rrarm"]}
SIM = {"rrarm-sim scenarios/mrac.yaml --no-figures": ["--no-figures"], "rrarm-sim scenarios/mrac.yaml (figures)": []}
CASADI = 'python -c "import casadi"'
NO_FIGURES, FIGURES = list(SIM)


def add_arguments(group) -> None:
    group.add_argument("--cmd-runs", type=int, default=None, help="runs of each command (default 7, 2 with --quick)")
    group.add_argument("--cmd-baseline", type=Path, default=None, metavar="DIR",
                       help="also time rrarm-sim from another checkout of rrarm (e.g. `git archive REV | tar -x -C DIR`), "
                            "side by side: its rrarm/ first on PYTHONPATH, run in DIR")


def _env(baseline: Path | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if baseline is not None:
        env["PYTHONPATH"] = str(baseline)
    return env


def _rrarm_sim() -> list[str]:
    exe = Path(sys.executable).with_name("rrarm-sim")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "rrarm.cli.sim"]


def _timed(cmd: list[str], baseline: Path | None = None) -> tuple[float, float]:
    """(wall s, CPU s of the process and everything it forked) of one run; RuntimeError if it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=baseline or ROOT, capture_output=True, text=True, env=_env(baseline))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def commands(tmp: Path, baseline: Path | None = None) -> dict[str, tuple[list[str], Path | None]]:
    """{row: (command, the baseline checkout it runs from or None)}."""
    out = {k: ([sys.executable, *args], None) for k, args in BASE.items()}
    out.update({k: ([*_rrarm_sim(), SCENARIO, "--out", str(tmp / f"run{i}"), "--no-progress", *args], None)
                for i, (k, args) in enumerate(SIM.items())})
    if baseline is not None:
        # The console entry point (rrarm.cli.sim:command, what the rrarm-sim script runs), as the other checkout has it.
        entry = ("import sys, rrarm.cli.sim as m; sys.argv[0] = 'rrarm-sim'; "
                 "raise SystemExit(getattr(m, 'command', m.main)())")
        out.update({f"baseline: {k}": ([sys.executable, "-c", entry, SCENARIO, "--out", str(tmp / f"base{i}"),
                                        "--no-progress", *args], baseline) for i, (k, args) in enumerate(SIM.items())})
    return out


def timings(runs: int, tmp: Path, baseline: Path | None = None) -> dict[str, tuple[list, list]]:
    """{command: ([wall s], [CPU s])}, after one unmeasured run of each."""
    cmds = commands(tmp, baseline)
    for cmd, where in cmds.values():
        _timed(cmd, where)
    samples = {k: ([], []) for k in cmds}
    for _ in range(runs):
        for k, (cmd, where) in cmds.items():
            wall, cpu = _timed(cmd, where)
            samples[k][0].append(wall)
            samples[k][1].append(cpu)
    return samples


PHASES = ("imports (rrarm.cli.sim and what it loads first)", "load_scenario (YAML, pydantic)",
          "stability certificates (verify_warning)", "simulation (run_scenario)",
          "outputs (write_outputs: timeseries.csv, metrics.json, figures)", "  of which timeseries.csv (on its thread)",
          "  of which metrics (build_report)", "  of which summary table (rich, while timeseries.csv is written)",
          "rest (arguments, output folder, marker, swap)")


def _phases_main(argv: list[str]) -> None:
    """In a fresh process: rrarm.cli.sim.main(argv) with timers around its phases, one JSON line
    {"wall": {phase: s}, "cpu": {phase: s}}; CPU is the calling thread's (time.thread_time: the
    timeseries.csv row its writer thread's, the others the main thread's).  argv: SCENARIO OUT [--no-figures]."""
    import contextlib
    import io
    t0, c0 = time.perf_counter(), time.thread_time()
    import rrarm.analysis.report as report
    import rrarm.cli.sim as cli
    import rrarm.scenario.runner as runner
    import rrarm.scenario.schema as schema
    import rrarm.stability.verify as verify
    T, C = {PHASES[0]: time.perf_counter() - t0}, {PHASES[0]: time.thread_time() - c0}

    def wrap(module, name, key):
        fn = getattr(module, name)

        def timed(*a, **k):
            t, c = time.perf_counter(), time.thread_time()
            try:
                return fn(*a, **k)
            finally:
                T[key] = T.get(key, 0.0) + time.perf_counter() - t
                C[key] = C.get(key, 0.0) + time.thread_time() - c
        setattr(module, name, timed)
    for module, name, key in ((schema, "load_scenario", PHASES[1]), (verify, "verify_warning", PHASES[2]),
                              (runner, "run_scenario", PHASES[3]), (report, "write_outputs", PHASES[4]),
                              (report, "write_timeseries", PHASES[5]), (report, "build_report", PHASES[6]),
                              (report, "summary", PHASES[7])):
        wrap(module, name, key)
    with contextlib.redirect_stdout(io.StringIO()):
        t, c = time.perf_counter(), time.thread_time()
        code = cli.main([argv[0], "--out", argv[1], "--no-progress", *argv[2:]])
        whole, whole_cpu = time.perf_counter() - t, time.thread_time() - c
    if code != 0:
        raise SystemExit(f"rrarm-sim exited {code}")
    T[PHASES[8]] = whole - sum(T.get(k, 0.0) for k in PHASES[1:5])
    C[PHASES[8]] = whole_cpu - sum(C.get(k, 0.0) for k in PHASES[1:5])
    print(json.dumps({"wall": T, "cpu": C}))


def phases(runs: int, tmp: Path, figures: bool) -> dict[str, dict[str, float]]:
    """{"wall": {phase: median s}, "cpu": {phase: median s}} over `runs` fresh processes."""
    samples: dict[str, dict[str, list]] = {"wall": {}, "cpu": {}}
    for r in range(runs):
        out = tmp / f"ph{r}"
        cmd = [sys.executable, "-c", "import sys; from bench.command import _phases_main; _phases_main(sys.argv[1:])",
               SCENARIO, str(out), *(() if figures else ("--no-figures",))]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=_env())
        shutil.rmtree(out, ignore_errors=True)
        if proc.returncode != 0:
            raise RuntimeError(f"phase run failed: {proc.stderr.strip()[-300:]}")
        for clock, values in json.loads(proc.stdout.strip().splitlines()[-1]).items():
            for k, v in values.items():
                samples[clock].setdefault(k, []).append(v)
    return {clock: {k: statistics.median(v) for k, v in values.items()} for clock, values in samples.items()}


def run(args):
    runs = args.cmd_runs or (2 if args.quick else 7)
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-cmd-") as name:
        tmp = Path(name)
        samples = timings(runs, tmp, args.cmd_baseline)
        ph = {True: phases(min(runs, 3), tmp, True), False: phases(min(runs, 3), tmp, False)}
    load1 = os.getloadavg()[0]
    wall = {k: statistics.median(v[0]) for k, v in samples.items()}
    cpu = {k: statistics.median(v[1]) for k, v in samples.items()}
    # Ratios per repetition (each pair a few seconds apart), then their median: a burst of load hits both.
    ratio = {k: statistics.median(a / b for a, b in zip(samples[k][0], samples[CASADI][0])) for k in samples}
    cpu_ratio = {k: statistics.median(a / b for a, b in zip(samples[k][1], samples[CASADI][1])) for k in samples}
    extra = statistics.median(f - n for f, n in zip(samples[FIGURES][0], samples[NO_FIGURES][0]))
    extra_cpu = statistics.median(f - n for f, n in zip(samples[FIGURES][1], samples[NO_FIGURES][1]))
    base_note = [] if args.cmd_baseline is None else [
        f"baseline: the same commands from {args.cmd_baseline} (its rrarm/ first on PYTHONPATH), timed in the same "
        "rounds; its figures add " + "{:.2f} s ({:.2f} s CPU) to its --no-figures.".format(
            statistics.median(f - n for f, n in zip(samples[f"baseline: {FIGURES}"][0], samples[f"baseline: {NO_FIGURES}"][0])),
            statistics.median(f - n for f, n in zip(samples[f"baseline: {FIGURES}"][1], samples[f"baseline: {NO_FIGURES}"][1])))]
    rows = [[k, fmt_s(wall[k]), fmt_ratio(ratio[k], 1.0), fmt_s(cpu[k]), fmt_ratio(cpu_ratio[k], 1.0)] for k in samples]
    yield Section("rrarm-sim scenarios/mrac.yaml, whole command",
                  markdown_table(["command", "wall s", "wall / import casadi", "CPU s", "CPU / import casadi"], rows),
                  [f"Median of {runs} runs each, fresh processes, the commands in turn after one unmeasured run of each; "
                   "the ratios are medians of the per-repetition ratios.  CPU = user + sys of the process and its forked "
                   "children (the figures are made by one worker process per core).  `--out <tmp> --no-progress`: timeseries.csv, "
                   "metrics.json and, without --no-figures, the PNG figures.",
                   f"1-min load average {load0:.2f} before, {load1:.2f} after ({os.cpu_count()} cores).", *base_note])
    trows = [[f"rrarm-sim {SCENARIO} --no-figures <= {TARGET_NO_FIGURES:g}x python -c \"import casadi\" (wall)",
              f"{fmt_ratio(ratio[NO_FIGURES], 1.0)} ({fmt_s(wall[NO_FIGURES])} vs {fmt_s(wall[CASADI])} s)",
              met(ratio[NO_FIGURES] <= TARGET_NO_FIGURES)],
             [f"all figures <= {TARGET_FIGURES_S:g} s on top of --no-figures (wall)", f"{extra:.2f} s ({extra_cpu:.2f} s CPU)",
              met(extra <= TARGET_FIGURES_S)]]
    yield Section("Targets (whole command)", markdown_table(["target", "measured", "status"], trows, "lrl"),
                  [f"CPU ratio of --no-figures to import casadi: {fmt_ratio(cpu_ratio[NO_FIGURES], 1.0)} (what an idle "
                   "2-core machine's wall ratio would be near, the command being mostly one process)."])
    prow = [[k, fmt_s(ph[True]["wall"].get(k)), fmt_s(ph[False]["wall"].get(k)), fmt_s(ph[False]["cpu"].get(k))]
            for k in PHASES]
    yield Section(f"Where rrarm-sim {SCENARIO} spends its time (s)",
                  markdown_table(["phase", "figures, wall", "--no-figures, wall", "--no-figures, CPU"], prow),
                  [f"Median of {min(runs, 3)} fresh processes running rrarm.cli.sim.main with timers around its phases "
                   "(bench/command.py::_phases_main); the interpreter's start-up is not in them.  With figures the "
                   "outputs overlap: workers forked before the run (rrarm.analysis.figure_workers; they import "
                   "matplotlib while the run goes on) build and write the figures while the parent writes "
                   "timeseries.csv (on a thread, formatted in C) and metrics.json, then waits; the 'of which' rows "
                   "are inside the outputs row (the summary table is rendered there, once the metrics are known, "
                   "while timeseries.csv is still being formatted).  CPU: the thread's own (time.thread_time), the "
                   "timeseries.csv row its "
                   "writer thread's, which runs beside the main thread's outputs row (the C formatting runs on "
                   "rrarm.analysis.csv_text's own threads, in no row)."])
