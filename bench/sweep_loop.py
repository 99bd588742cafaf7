"""Gain sweeps: runs per second of scenarios/mrac.yaml (400 s, dt = 1 ms) with a new K_D each run.

Candidates, measured in the same process, repetitions interleaved, medians:

- baked: ``simulate(..., parametric=False)``, every number a constant of the code, so every new
  gain is a new loop (SX graph, C generation, gcc, load) -- what every run paid before one loop was
  compiled per structure; in a temporary XDG_CACHE_HOME, fewer repetitions;
- scenario: the rrarm-sim path, ``rrarm.simulate(parse_scenario(data))`` with the gain changed in
  the scenario's data (validation, building plant, controller and reference, the run);
- reused loop: ``rrarm.sim.simulate.simulate(plant, controller, reference)`` with a new controller;
- batched: ``rrarm.sim.simulate_batch`` of N = 8 and 32 gain sets on 1 and 2 threads (each chunk
  of all N runs in one pass, the library's functions called through ctypes, the runs split among
  the threads).

Then the fixed cost of one run with its loop set up: wall time minus the time inside the compiled
calls (chunk, sample, signals), for a one-chunk horizon (5 s) and the whole 400 s.
"""
from __future__ import annotations

import copy
import os
import statistics
import tempfile
import time
from unittest import mock

from ._common import ROOT, Section, fmt_ratio, markdown_table

ORDER = 35
BATCH_SIZES = (8, 32)
THREADS = (1, 2)
QUICK_T_FINAL = 40.0
_pc = time.perf_counter


def add_arguments(group) -> None:
    group.add_argument("--sweep-baked", type=int, default=None,
                       help="runs of the baked candidate (each compiles a loop; default 2, 1 with --quick)")


def _setup(t_final):
    import yaml

    import rrarm
    from rrarm.scenario.schema import parse_scenario

    path = ROOT / "scenarios" / "mrac.yaml"
    data = yaml.safe_load(path.read_text())
    data["simulation"]["t_final"] = t_final
    data["expect"] = {}
    s = parse_scenario(data, str(path))
    (c,) = s.build_controllers().values()
    rrarm.simulate(s)                                  # the loop of this structure, set up once
    return data, s.build_plant(), c, s.reference.build(), s.simulation


def _gain(c, k: int):
    import dataclasses
    return dataclasses.replace(c, inner=dataclasses.replace(c.inner, K_D=c.inner.K_D * (1.0 + 0.01 * k)))


def run(args):
    import numpy as np

    import rrarm
    import rrarm.sim
    import rrarm.sim.simulate as sim_module
    from rrarm.scenario.schema import parse_scenario
    from rrarm.sim import loop_cache

    t_final = QUICK_T_FINAL if args.quick else 400.0
    load0 = os.getloadavg()[0]
    data, plant, c, ref, sim = _setup(t_final)
    kw = dict(t_final=sim.t_final, dt=sim.dt, output_dt=sim.output_dt)
    counter = iter(range(1, 10**9))
    T: dict[str, list] = {}

    def scenario_run():
        d = copy.deepcopy(data)
        d["controller"]["adaptive"]["K_D"] = 100.0 * (1.0 + 0.01 * next(counter))
        rrarm.simulate(parse_scenario(d, "mrac.yaml"))

    def reused_run():
        sim_module.simulate(plant, _gain(c, next(counter)), ref, **kw)

    def batch(N, threads):
        def go():
            base = next(counter)
            out = rrarm.sim.simulate_batch(plant, [_gain(c, base + k) for k in range(N)], ref, n_threads=threads, **kw)
            assert all(isinstance(r, rrarm.SimResult) for r in out)
        return go

    candidates = {"scenario (rrarm-sim path)": (scenario_run, 1), "reused loop": (reused_run, 1)}
    for N in BATCH_SIZES:
        for threads in THREADS:
            candidates[f"batched N = {N}, {threads} thread{'s' if threads > 1 else ''}"] = (batch(N, threads), N)
    for f, _ in candidates.values():
        f()                                           # warm: the mapped functions of each N
    builds = loop_cache.build_count()
    for _ in range(args.repeats):
        for name, (f, runs) in candidates.items():
            t0 = _pc()
            f()
            T.setdefault(name, []).append((_pc() - t0) / runs)
    rebuilt = loop_cache.build_count() - builds

    # baked: a compile per gain, into a temporary cache folder
    n_baked = args.sweep_baked if args.sweep_baked is not None else (1 if args.quick else 2)
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-") as tmp, mock.patch.dict(os.environ, {"XDG_CACHE_HOME": tmp}):
        for _ in range(n_baked):
            t0 = _pc()
            sim_module.simulate(plant, _gain(c, next(counter)), ref, parametric=False, **kw)
            T.setdefault("baked (a loop compiled per gain)", []).append(_pc() - t0)

    ref_name = "reused loop"
    per_run = {name: statistics.median(v) for name, v in T.items()}
    order = ["baked (a loop compiled per gain)", "scenario (rrarm-sim path)", ref_name,
             *(n for n in candidates if n.startswith("batched"))]
    rows = [(name, f"{per_run[name] * 1e3:,.1f}", f"{1.0 / per_run[name]:,.1f}", fmt_ratio(per_run[ref_name], per_run[name]))
            for name in order if name in per_run]
    table = markdown_table(["candidate", "ms per run", "runs / s", "speed vs reused loop"], rows)
    notes = [f"scenarios/mrac.yaml, {t_final:g} s of RK4 at dt = {sim.dt:g} s ({round(t_final / sim.dt):,} steps), "
             f"a new K_D every run; medians of {args.repeats} repetitions (baked: {n_baked} runs); "
             f"loops set up during the timed repetitions: {rebuilt} (0: no gain recompiled).",
             f"{os.cpu_count()} cores, 1-min load average {load0:.2f} before and {os.getloadavg()[0]:.2f} after the "
             "runs: the 2-thread rows gain only from a core nobody else is using.",
             "scenario - reused loop: validating the scenario data and building plant, controller and reference."]
    sections = [Section("Runs per second of a gain sweep", table, notes)]
    sections.append(_fixed_cost(sim_module, plant, c, ref, kw, args.repeats, np))
    return sections


def _fixed_cost(sim_module, plant, c, ref, kw, repeats: int, np) -> Section:
    """Wall time of simulate() minus the time inside the compiled calls (buffered), per horizon."""
    inside = [0.0]
    plain = sim_module.buffered

    def timed(f):
        call = plain(f)

        def g(*a):
            t0 = _pc()
            call(*a)
            inside[0] += _pc() - t0
        return g

    rows = []
    with mock.patch.object(sim_module, "buffered", timed):
        for t_final in (5.0, kw["t_final"]):
            over, compiled = [], []
            for k in range(max(10, 3 * repeats)):
                inside[0] = 0.0
                t0 = _pc()
                sim_module.simulate(plant, _gain(c, k), ref, **{**kw, "t_final": t_final})
                over.append(_pc() - t0 - inside[0])
                compiled.append(inside[0])
            rows.append((f"{t_final:g} s ({round(t_final / kw['output_dt']):,} samples)",
                         f"{statistics.median(compiled) * 1e3:,.2f}", f"{statistics.median(over) * 1e3:,.2f}"))
    return Section("Cost of a run beyond its compiled work (loop set up)",
                   markdown_table(["horizon", "compiled calls, ms", "everything else, ms"], rows),
                   ["'everything else': the structure key and w (walking the controller and reference), the "
                    "look-up, buffers, grid and limit checks, the divergence checks and storing the samples into "
                    "the SimResult (the part that grows with the samples: copies of about 40 columns per sample)."])
