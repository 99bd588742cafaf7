"""`make derive` per shipped robot: derivation + code generation time and generated C size.

Each robot of robots/ is derived into a temporary folder by derive.write.write_robot (what
`make derive` runs for it), in a fresh spawned process per repetition so SymPy's caches start
empty; imports are not timed.
"""
from __future__ import annotations

import multiprocessing as mp
import statistics
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, fmt_s, markdown_table

ORDER = 15


def _child(path: str, out) -> None:
    import sys
    sys.path.insert(0, str(ROOT))
    from derive.description import load_description
    from derive.write import write_robot

    desc = load_description(path)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_robot(desc, Path(path).read_bytes(), Path(tmp) / desc.name)
        elapsed = time.perf_counter() - t0
        c_bytes = sum(p.stat().st_size for p in (Path(tmp) / desc.name).glob("*.c"))
    out.put((elapsed, c_bytes))


def run(args):
    repeats = min(args.repeats, 3)
    ctx = mp.get_context("spawn")
    rows = []
    for path in sorted((ROOT / "robots").glob("*.yaml")):
        times, size = [], None
        for _ in range(repeats):
            out = ctx.Queue()
            proc = ctx.Process(target=_child, args=(str(path), out))
            proc.start()
            elapsed, size = out.get(timeout=600)
            proc.join()
            times.append(elapsed)
        rows.append([path.stem, f"{len(times)}", fmt_s(statistics.median(times)), f"{size / 1024:,.0f}"])
    notes = [f"Median of {repeats} repetitions, each in a fresh process.",
             "rr's time includes its Lyapunov certificates (derive/certificates/), proved on the RR derivation.",
             "C size: the generated dynamics and the CPython binding (<prefix>dynamics.c + <prefix>module.c)."]
    yield Section("make derive, per shipped robot", markdown_table(["robot", "reps", "time s", "generated C KiB"], rows),
                  notes)
