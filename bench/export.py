"""Exported controller: the step of the PUMA 560's Slotine-Li controller as C (rrarm-export), per call.

scenarios/puma560_adaptive.yaml's `adaptive` controller (60 theta_hat, the sinusoid reference
generator included), exported by rrarm-export and built with its Makefile's flags
(gcc -O2 -std=c99; and -O3 -march=native); bench/c/export_step.c steps it 10^6 times over 4096
varying states, each call timed by clock_gettime (its own cost, timed on an empty body,
subtracted).  Goals: median <= 2 us, worst case <= 10 us.  Also the code size (text of the
objects, the generated source).
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

from ._common import BENCH_DIR, ROOT, Section, cache_dir, digest, fmt_ns, markdown_table, met

ORDER = 40
FLAGS = {"-O2 (the export's Makefile)": ("-O2", "-std=c99"), "-O3 -march=native": ("-O3", "-march=native", "-std=c99")}


def add_arguments(group) -> None:
    group.add_argument("--export-calls", type=int, default=None, help="steps timed (default 10^6; 10^5 with --quick)")


def export_folder() -> tuple[Path, int]:
    """The export of the bench's controller in the bench cache, and its step's operation count."""
    import rrarm
    from rrarm.export.build import plan_of
    from rrarm.export.files import render
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "puma560_adaptive.yaml")
    plan = plan_of(scenario, "adaptive")
    files = render(plan, "rrarm_ctrl", "bench", "scenarios/puma560_adaptive.yaml",
                   rrarm.__version__)
    folder = cache_dir("export-" + digest(*(f"{k}\n{v}" for k, v in sorted(files.items()))))
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder, plan.step.n_instructions()


def build(folder: Path, label: str, flags: tuple) -> tuple[Path, int]:
    """(driver, text bytes of the library's objects) built with flags."""
    exe = folder / f"export_step_{digest(label)}"
    objects = []
    for src in ("rrarm_ctrl.c", "rrarm_ctrl_math.c"):
        obj = folder / f"{src[:-2]}_{digest(label)}.o"
        subprocess.run(["gcc", *flags, "-c", str(folder / src), "-o", str(obj)], check=True)
        objects.append(obj)
    subprocess.run(["gcc", *flags, f"-I{folder}", str(BENCH_DIR / "c" / "export_step.c"), *map(str, objects),
                    "-o", str(exe), "-lm"], check=True)
    sizes = subprocess.run(["size", *map(str, objects)], capture_output=True, text=True, check=True).stdout
    text = sum(int(line.split()[0]) for line in sizes.splitlines()[1:])
    return exe, text


def run(args):
    calls = args.export_calls or (100_000 if args.quick else 1_000_000)
    folder, instructions = export_folder()
    rows, results = [], {}
    for label, flags in FLAGS.items():
        exe, text = build(folder, label, flags)
        out = subprocess.run([str(exe), str(calls)], capture_output=True, text=True, check=True).stdout
        r = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}
        results[label] = r
        rows.append([label, fmt_ns(r["median"]), fmt_ns(r["mean"]), fmt_ns(r["p99"]), fmt_ns(r["p999"]),
                     fmt_ns(r["p9999"]), fmt_ns(r["max"]), f"{text / 1024:.0f}"])
    load = os.getloadavg()[0]
    source = sum((folder / f).stat().st_size for f in ("rrarm_ctrl.c", "rrarm_ctrl_math.c", "rrarm_ctrl.h"))
    head = results["-O2 (the export's Makefile)"]
    table = markdown_table(["build", "median ns", "mean ns", "p99 ns", "p99.9 ns", "p99.99 ns", "max ns",
                            "code KiB"], rows)
    goals = markdown_table(["goal", "measured (-O2)", "status"], [
        ["median step <= 2 us", fmt_ns(head["median"]), met(head["median"] <= 2000)],
        ["worst-case step <= 10 us", fmt_ns(head["max"]), met(head["max"] <= 10_000)]])
    notes = [f"{calls:,} steps of scenarios/puma560_adaptive.yaml's Slotine-Li controller (6 joints, 60 theta_hat, "
             "the reference generator included) over 4096 varying states; per-call clock_gettime, its median "
             f"cost ({head['overhead']:.0f} ns) subtracted; mean: an untimed pass of the same steps.",
             "max: the slowest of all the calls by the wall clock, on a shared machine (preemption and interrupts "
             "included; the percentiles show how rare such calls are).  The step is straight-line code of "
             f"{instructions:,} CasADi operations (no loop, no branch on the data but inside libm); the tail beyond "
             f"p99 is the scheduling of a shared machine (1-minute load average {load:.1f} after the runs), not "
             "measured on an isolated core.",
             f"code: text of rrarm_ctrl.o + rrarm_ctrl_math.o; the sources are {source / 1024:.0f} KiB."]
    return [Section("Exported PUMA 560 Slotine-Li step (C99, libm only)", table, notes),
            Section("Targets (exported controller)", goals)]
