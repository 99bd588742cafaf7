"""gcc -O1, -O2, -O3 on rrarm's generated C: compile time against run time, per robot function and per closed loop.

- Robot functions (puma560, and example-robot-data's panda, 7 joints): each function's unit of
  <prefix>dynamics.c (rrarm/model/csplit.py, as rrarm compiles it) compiled with -On -fPIC -c; its
  compile time is the compiler's user + system CPU seconds (a shared machine's wall clock is not
  the compiler's work); per call: bench/spatial.py's C loop over the whole <prefix>dynamics.c
  compiled with the same -On as its own translation unit (the same bodies), the three loops run
  alternately.
- The closed loop of scenarios/puma560_adaptive.yaml's Slotine-Li law: its generated C (what
  rrarm compiles, calls of the robot's functions) compiled with -On, linked with the objects
  of the functions it calls; per RK4 step: its compiled chunk through buffers (medians of 15
  chunks), the three libraries alternated.
"""
from __future__ import annotations

import os
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from ._common import BENCH_DIR, Section, fmt_ns, markdown_table
from .dynamics import time_loops
from .spatial import C_LOOP, _array

ORDER = 16
LEVELS = ("-O1", "-O2", "-O3")
FUNCTIONS = ("H", "forward_dynamics", "inverse_dynamics", "Y")


def _cpu_of(cmd: list[str], cwd=None) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, cwd=cwd, check=True, capture_output=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def functions_section(name: str, repeats: int, quick: bool):
    from rrarm.model import compiled
    from rrarm.model.csplit import split_units

    from .pinocchio_codegen import load_robot
    robot, where = load_robot(name)
    if robot is None:
        return Section(f"{name}: not measured", "(no table)", [where])
    prefix, folder, n = robot.manifest["prefix"], robot.folder, robot.n
    units = split_units((folder / f"{prefix}dynamics.c").read_text())
    cc = os.environ.get("CC") or "gcc"
    cpu: dict = {}
    exes = {}
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-opt-") as tmp:
        tmp = Path(tmp)
        for f in FUNCTIONS:
            (tmp / f"{f}.c").write_text(units[prefix + f])
        for _ in range(1 if quick else min(repeats, 3)):
            for level in LEVELS:
                for f in FUNCTIONS:
                    flags = [level, *compiled.FLAGS]
                    cpu.setdefault((level, f), []).append(_cpu_of([cc, *flags, "-c", f"{f}.c", "-o", f"{f}{level}.o"], tmp))
        (tmp / "c_loop.c").write_text(C_LOOP)
        (tmp / "params.h").write_text(f"static const double P[] = {_array(robot.p)};\n")
        for level in LEVELS:
            dyn = tmp / f"dynamics{level}.o"
            subprocess.run([cc, level, "-c", str(folder / f"{prefix}dynamics.c"), "-o", str(dyn)], check=True)
            exe = tmp / f"loop{level}"
            subprocess.run([cc, "-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", f"-DNDOF={n}", f"-DPREFIX={prefix}",
                            f'-DHEADER="{prefix}dynamics.h"', f"-I{tmp}", f"-I{BENCH_DIR / 'c'}", f"-I{folder}",
                            str(tmp / "c_loop.c"), str(dyn), "-o", str(exe), "-lm"], check=True)
            exes[level] = exe
        calls = 100_000 if quick else 300_000
        loops, checks = time_loops(exes, calls, repeats)
    rows = []
    for f in FUNCTIONS:
        row = [f, f"{len(units[prefix + f]) / 1024:,.0f}"]
        row += [f"{statistics.median(cpu[level, f]):.2f}" for level in LEVELS]
        row += [fmt_ns(loops.get(level, {}).get(f)) for level in LEVELS]
        rows.append(row)
    total = [sum(statistics.median(cpu[level, f]) for f in FUNCTIONS) for level in LEVELS]
    rows.append(["all four", "", *(f"{t:.2f}" for t in total), "", "", ""])
    same = all(abs(checks[lv][f] - checks["-O3"][f]) <= 1e-12 * max(1.0, abs(checks["-O3"][f]))
               for lv in LEVELS for f in FUNCTIONS if lv in checks and f in checks[lv])
    header = [f"{name} (n={n})", "unit kB", *(f"{lv} compile CPU s" for lv in LEVELS),
              *(f"{lv} ns/call" for lv in LEVELS)]
    notes = [where] if where else []
    notes += [f"Compile: median CPU seconds of gcc (user + system) per unit; per call: median of {repeats} runs of "
              f"{calls:,} calls over 65536 states, the three binaries alternated.",
              f"Checksums (sum of every output over all calls) of -O1 and -O2 equal -O3's: {'yes' if same else 'NO'} "
              "(no -ffast-math: x86-64 SSE2 arithmetic is the same at every level).",
              f"1-min load average {os.getloadavg()[0]:.2f}."]
    return Section(f"{name}: robot functions at -O1, -O2, -O3", markdown_table(header, rows), notes)


def loop_section(repeats: int):
    import casadi as ca
    import rrarm
    from rrarm.model import compiled, symbolic
    from rrarm.sim import loop_cache
    from rrarm.sim.closed_loop import LOOP_FLAGS, buffered
    from rrarm.sim.simulate import closed_loop

    from ._common import ROOT
    sc = rrarm.load_scenario(ROOT / "scenarios" / "puma560_adaptive.yaml")
    sim = sc.simulation
    loop = closed_loop(sc.build_plant(), sc.build_controllers()["adaptive"], sc.reference.build(), sim.t_final,
                       sim.dt, sim.output_dt)
    fns = loop.compiled()
    source = loop_cache.library(loop).parent / "rrarm_closed_loop.c"
    objects = [str(o) for folder, names in symbolic.calls_in([loop.chunk]).items()
               for o in compiled.objects(folder, names)]
    cc = os.environ.get("CC") or "gcc"
    chunks, cpu = {}, {}
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-opt-loop-") as tmp:
        for level in LEVELS:
            lib = Path(tmp) / f"loop{level}.so"
            cpu[level] = _cpu_of([cc, level, *LOOP_FLAGS, str(source), *objects, "-o", str(lib), "-lm"])
            chunks[level] = buffered(ca.external("rrarm_cl_chunk", str(lib)))
        z, w = np.ascontiguousarray(loop.initial()), np.ascontiguousarray(loop.w)
        M, k = loop.samples_per_chunk, loop.steps_per_sample
        Z = {lv: np.empty((M, loop.nz)) for lv in LEVELS}
        T = {lv: [] for lv in LEVELS}
        for _ in range(max(5, repeats * 3)):
            for lv in LEVELS:
                t0 = time.perf_counter()
                chunks[lv](z, w, Z[lv])
                T[lv].append(time.perf_counter() - t0)
    same = all(np.array_equal(Z[lv], Z["-O3"]) for lv in LEVELS)
    rows = [[lv, f"{cpu[lv]:.2f}", fmt_ns(statistics.median(T[lv]) / (M * k) * 1e9)] for lv in LEVELS]
    del fns
    return Section("puma560_adaptive's closed loop (Slotine-Li) at -O1, -O2, -O3",
                   markdown_table(["level", "compile CPU s", "ns per RK4 step"], rows),
                   [f"The loop's C ({source.stat().st_size / 1024:,.0f} kB: the law and RK4, calls of the robot's "
                    "functions) compiled at each level and linked with the functions' objects as rrarm compiles them (rrarm.model.compiled.unit_flags); per step: median of "
                    f"{max(5, repeats * 3)} chunks of {M} samples x {k} steps, the three alternated.",
                    f"The states after one chunk are bit-identical at the three levels: {'yes' if same else 'NO'}.",
                    f"1-min load average {os.getloadavg()[0]:.2f}."])


def run(args):
    for name in ("puma560", "panda"):
        yield functions_section(name, args.repeats, args.quick)
    yield loop_section(args.repeats)
