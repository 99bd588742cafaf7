"""The joint limit of rrarm-derive: derive time, generated C size and compile time per number of joints.

For n joints, a planar chain (SymPy, derive/lagrange.py; standard theta, revolute links of
alternating lengths) and a spatial one (CasADi SX, derive/spatial/; a standard-DH table of revolute
joints with alternating alpha = +-pi/2 and non-zero a and d, the shape of a 7-DOF arm) are
derived by derive.write.write_robot into a temporary folder -- what rrarm-derive does after
reading the file -- and then compiled as the first Robot.load compiles them
(rrarm.model.native.compile_extension: <prefix>dynamics.c + <prefix>module.c, gcc -O3).
Each (kind, n) runs once in a fresh spawned process (imports not timed); a derivation or compile
over the CPU-time limit is stopped and reported as '> limit'.  The times are CPU seconds (the
process's own for the derivation, gcc's for the compile): on a shared machine the wall time is
the CPU time stretched by the load, which says nothing about rrarm.  The descriptions are built here
without derive's joint limit (derive.inputs.MAX_JOINTS), which this table chooses.
"""
from __future__ import annotations

import multiprocessing as mp
import queue
import tempfile
import time
from pathlib import Path

from ._common import ROOT, Section, markdown_table

ORDER = 16

PLANAR = (2, 3, 4, 5, 6, 7, 8, 9)
SPATIAL = (2, 4, 6, 7, 8, 9, 10, 12)


def add_arguments(group) -> None:
    group.add_argument("--limit-kinds", nargs="+", choices=("planar", "spatial"), default=("planar", "spatial"),
                       help="which chains to measure (default both)")
    group.add_argument("--limit-cpu", type=float, default=300.0,
                       help="stop one derivation (and, separately, its compile) after this many CPU seconds (default 300)")


def planar_description(n: int) -> dict:
    return {"name": f"planar{n}", "links": [{"length": 0.5 if i % 2 else 0.4, "mass": 2.0 - 0.1 * i}
                                            for i in range(n)]}


def spatial_description(n: int) -> dict:
    rows = []
    for i in range(n):
        rows.append({"a": 0.1 if i % 3 else 0.0, "alpha": "pi/2" if i % 2 else "-pi/2", "d": 0.3 if i % 2 else 0.05,
                     "mass": 3.0 - 0.2 * i, "com": [0.01, -0.05, 0.02],
                     "inertia": [[0.02, 0.001, 0.0], [0.001, 0.03, 0.0], [0.0, 0.0, 0.025]]})
    return {"name": f"spatial{n}", "convention": "standard", "dh": rows}


def _child(kind: str, n: int, cpu_limit: float, out) -> None:
    import resource
    # The limit is on CPU time, not wall time: on a loaded machine a child may wait for a core for
    # minutes.  SIGXCPU ends it past the limit; gcc inherits the same limit.
    resource.setrlimit(resource.RLIMIT_CPU, (int(cpu_limit), int(cpu_limit) + 5))
    try:
        _derive_and_compile(kind, n, out)
    except Exception as exc:       # noqa: BLE001 -- reported in the table
        out.put(("error", f"{type(exc).__name__}: {exc}".splitlines()[0]))


def _children_cpu() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _derive_and_compile(kind: str, n: int, out) -> None:
    import sys
    sys.path.insert(0, str(ROOT))
    from derive.description import RobotDescription
    from derive.spatial.dh import SpatialDescription, chain_of
    from derive.write import write_robot
    from rrarm.model.native import compile_extension

    if kind == "planar":
        desc = RobotDescription.model_validate(planar_description(n))
    else:
        desc = chain_of(SpatialDescription.model_validate(spatial_description(n)))
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-limits-") as tmp:
        folder = Path(tmp) / desc.name
        t0 = time.process_time()
        write_robot(desc, b"bench", folder)
        t_derive = time.process_time() - t0
        c_bytes = sum(p.stat().st_size for p in folder.glob("*.c"))
        out.put(("derived", t_derive, c_bytes))
        t0 = _children_cpu()
        compile_extension(target=Path(tmp) / "lib.so", robot=folder)
        out.put(("compiled", _children_cpu() - t0))


def _next(out, proc):
    """The child's next message, or None once it has ended without one (killed past its limit)."""
    while True:
        try:
            return out.get(timeout=1.0)
        except queue.Empty:
            if not proc.is_alive():
                try:
                    return out.get_nowait()
                except queue.Empty:
                    return None


def measure(kind: str, n: int, cpu_limit: float) -> tuple:
    """(derive s, C bytes, compile s); None for a step that did not finish within ``cpu_limit``
    CPU seconds; RuntimeError for a step that failed."""
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    proc = ctx.Process(target=_child, args=(kind, n, cpu_limit, out))
    proc.start()
    derived = compiled = None
    try:
        derived = _next(out, proc)
        if derived is not None and derived[0] != "error":
            compiled = _next(out, proc)
    finally:
        proc.join(timeout=60)          # its temporary folder is removed on the way out
        if proc.is_alive():
            proc.kill()
            proc.join()
    for step in (derived, compiled):
        if step is not None and step[0] == "error":
            raise RuntimeError(f"{kind} n = {n}: {step[1]}")
    return (derived[1] if derived else None, derived[2] if derived else None, compiled[1] if compiled else None)


def _s(x, limit) -> str:
    return f"> {limit:.0f} s" if x is None else f"{x:.2f}" if x < 10 else f"{x:.0f}"


def run(args):
    limit = args.limit_cpu
    rows = []
    for kind, sizes in (("planar", PLANAR), ("spatial", SPATIAL)):
        if kind not in args.limit_kinds:
            continue
        for n in sizes:
            t_derive, size, t_cc = measure(kind, n, limit)
            total = None if t_derive is None or t_cc is None else t_derive + t_cc
            rows.append([kind, n, _s(t_derive, limit), "—" if size is None else f"{size / 2**20:.2f}",
                         "—" if t_derive is None else _s(t_cc, limit), _s(total, limit)])
            if t_derive is None or t_cc is None or total > limit:
                break                   # a longer chain takes longer still
    yield Section("rrarm-derive per number of joints",
                  markdown_table(["kind", "joints", "derive CPU s", "C MiB", "compile CPU s", "total CPU s"], rows,
                                 "lrrrrr"),
                  ["One run per row, each in a fresh process; derive = write_robot (SymPy or CasADi SX derivation, "
                   "base parameters, lemmas, C code generation, files); compile = the first Robot.load's gcc -O3 of "
                   "<prefix>dynamics.c + <prefix>module.c.  CPU seconds: on an idle machine the wall time is about "
                   "the same (one core each).",
                   "planar: revolute links, standard theta; spatial: a standard-DH table of revolute joints, "
                   "alternating alpha = +-pi/2.",
                   f"Rows stop at the first n past the CPU-time limit ({limit:.0f} s)."])

