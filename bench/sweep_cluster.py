"""A sweep on Dask: runs per second of rrarm-sweep's execution on a LocalCluster of 1 and 2 worker
processes (one thread each), the same plan for both.

The plan: scenarios/mrac.yaml at its full 400 s with K_D drawn per run (Monte-Carlo, a fixed seed),
so every run reuses its worker's compiled loop (one structure); each worker loads or compiles that
loop once, before the timed repetitions (a warm-up sweep).  Timed: rrarm.sweep.execute.execute over
the plan's chunks into a fresh folder, per repetition; medians.  The goal of the sweeps issue:
2 workers at least 1.8x one worker (on 2 cores).
"""
from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, fmt_ratio, markdown_table

ORDER = 36
WORKERS = (1, 2)

SWEEP = """name: bench_cluster
base: {base}
overrides:
  simulation.t_final: {t_final}
monte_carlo:
  seed: 7
  draws: {draws}
  vary:
    controller.adaptive.K_D: {{uniform: [80.0, 120.0]}}
metrics: [max_abs_e_settled]
"""


def _plan(tmp: Path, draws: int, t_final: float):
    from rrarm.sweep.plan import make_plan
    path = tmp / "bench_cluster.yaml"
    path.write_text(SWEEP.format(base=ROOT / "scenarios" / "mrac.yaml", t_final=t_final, draws=draws))
    return make_plan(path, yes=True)


def run(args):
    from rrarm.sweep.execute import connect, execute
    from rrarm.sweep.folder import SweepFolder

    draws, t_final = (8, 100.0) if args.quick else (24, 400.0)
    rows, per_run = [], {}
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-sweep-") as tmp:
        tmp = Path(tmp)
        plan = _plan(tmp, draws, t_final)
        n_runs = sum(len(c.runs) for c in plan.chunks)
        for workers in WORKERS:
            client, cluster = connect(None, workers=workers)
            try:
                times = []
                for k in range(min(args.repeats, 3) + 1):            # the first one warms every worker's loop
                    folder = SweepFolder(tmp / f"w{workers}-{k}", plan)
                    folder.path.mkdir()
                    t0 = time.perf_counter()
                    failed = execute(plan, folder, client)
                    if failed:
                        raise RuntimeError(f"bench sweep: chunks failed: {failed}")
                    times.append(time.perf_counter() - t0)
                per_run[workers] = statistics.median(times[1:]) / n_runs
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    for workers in WORKERS:
        rows.append((f"{workers} worker{'s' if workers > 1 else ''}", f"{per_run[workers] * 1e3:,.1f}",
                     f"{1.0 / per_run[workers]:,.2f}", fmt_ratio(per_run[1], per_run[workers])))
    table = markdown_table(["LocalCluster", "ms per run", "runs / s", "speed vs 1 worker"], rows)
    notes = [f"{n_runs} runs of scenarios/mrac.yaml ({t_final:g} s, dt = 1 ms) with K_D drawn per run, in "
             f"{len(plan.chunks)} chunks; medians of {min(args.repeats, 3)} repetitions after a warm-up sweep.",
             "Goal: 2 workers at least 1.8x one worker.",
             f"{os.cpu_count()} cores, 1-min load average {os.getloadavg()[0]:.2f} after the runs."]
    return [Section("Sweep on a Dask LocalCluster, runs per second", table, notes)]
