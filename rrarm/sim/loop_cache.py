"""The compiled closed loops of this process, one per structure (rrarm.sim.closed_loop), and the
counters that show when one was built.

    functions(loop, compiled) -> LoopFunctions      a dict look-up when the structure is known
    stats() -> {"loops": ..., "graphs": ..., "compilations": ..., "disk": ..., "hits": ...}
    build_count()                                   loops set up in this process (built or loaded)

A structure is set up at most once per process (until evicted: the LOOPS_KEPT most recently
used stay): on disk its library is found by the structure's key (<cache>/closed_loop/<key>/,
verified against its record before it is loaded: rrarm.model.ccompile), so a fresh process loads
it without building any expression graph; otherwise the graph is built, its C generated and
compiled once.  A loop whose structure cannot be keyed (rrarm.sim.twin.Unkeyable) is built for
its run only.  A controller whose law does not build on symbols (it converts a gain with float()
or NumPy) is remembered, and its runs use the loop with every number baked in (a structure per
set of numbers): slower to set up, never wrong.
"""
from __future__ import annotations

import dataclasses
import threading
from collections import Counter, OrderedDict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

from rrarm.model import ccompile, symbolic
from rrarm.model import compiled as robot_code

LIBRARY = "rrarm_closed_loop.so"
LOOPS_KEPT = 64                  # compiled loops kept loaded (a sweep of fallback controllers grows)
_loops: OrderedDict = OrderedDict()            # (digest, compiled) -> LoopFunctions
_layouts: dict = {}                            # signal digest -> (signal layout, extra names)
_unparametric: set = set()                     # digests whose law did not build on symbols
_libraries: dict = {}                          # digest -> the compiled library's path
_stats: Counter = Counter()
_lock = threading.RLock()


def count(what: str) -> None:
    with _lock:
        _stats[what] += 1


def stats() -> dict:
    """loops: structures set up (built or loaded from disk); graphs: expression graphs built;
    compilations: C compilations started; disk: libraries loaded from the disk cache; hits:
    runs served by a loop already set up in this process."""
    return {k: _stats[k] for k in ("loops", "graphs", "compilations", "disk", "hits")}


def build_count() -> int:
    """Closed loops set up in this process: a run that changes only numbers does not add one."""
    return _stats["loops"]


def clear() -> None:
    """Forget the loops of this process (the disk cache stays)."""
    with _lock:
        _loops.clear()
        _layouts.clear()
        _libraries.clear()
        _unparametric.clear()


def resolved(loop):
    """loop, or the same loop with its numbers baked in when its law failed on symbols."""
    s = loop.structure
    if s.parametric and s.digest in _unparametric:
        return dataclasses.replace(loop, parametric=False)
    return loop


def functions(loop, compiled: bool):
    """The LoopFunctions of loop's structure (loop as resolved(); see there)."""
    loop = resolved(loop)
    digest = loop.structure.digest
    if digest is None:
        count("loops")
        return _build(loop, compiled)
    key = (digest, compiled)
    with _lock:
        fns = _loops.get(key)
        if fns is not None:
            _stats["hits"] += 1
            _loops.move_to_end(key)
            return fns
        try:
            fns = _build(loop, compiled)
        except ccompile.CompilerError:
            raise
        except Exception:
            if not loop.structure.parametric:
                raise
            # The law converted a symbol to a number (float(), NumPy, an `if` on a gain): this
            # structure runs with its numbers baked in from now on.
            _unparametric.add(digest)
            return functions(dataclasses.replace(loop, parametric=False), compiled)
        _stats["loops"] += 1
        _loops[key] = fns
        _layouts[loop.structure.signal_digest] = fns.layout
        while len(_loops) > LOOPS_KEPT:
            _loops.popitem(last=False)
    return fns


def check_against_baked(loop, points: int = 3) -> None:
    """ValueError unless the parametric loop's derivative and signals, at w, equal those of the
    same loop with its numbers baked in, at a few seeded random states.  Run once per structure
    when its graph is built: a law that converts a symbol to a number where `as_ca` belongs
    (float() of an SX is NaN, silently) is caught here and falls back to baked numbers."""
    import dataclasses as dc

    import numpy as np
    loop = getattr(loop, "continuous", loop)     # a sampled-data loop: the law of its continuous loop
    baked = dc.replace(loop, parametric=False)
    rng = np.random.default_rng(20240229)
    p = loop.plant.parameter_vector()
    x0 = np.concatenate([loop.plant.initial_state(), loop.controller.initial_state()])
    for _ in range(points):
        x, t = x0 + rng.uniform(0.05, 0.5, size=loop.nx) * rng.choice([-1.0, 1.0], size=loop.nx), rng.uniform(0.0, 10.0)
        pairs = [(loop.ode(x, t, p, loop.w), baked.ode(x, t, p, baked.w))]
        pairs += list(zip(_outs(loop.signals(x, t, loop.w)), _outs(baked.signals(x, t, baked.w))))
        for a, b in pairs:
            a, b = np.asarray(a, float), np.asarray(b, float)
            scale = 1.0 + max(np.nanmax(np.abs(b), initial=0.0), 0.0)
            if a.shape != b.shape or not np.allclose(a, b, rtol=1e-9, atol=1e-9 * scale, equal_nan=True):
                raise ValueError("the law built on symbols differs from the law on numbers")


def _outs(v) -> list:
    return list(v) if isinstance(v, (list, tuple)) else [v]


def _build(loop, compiled: bool):
    from rrarm.sim.closed_loop import LoopFunctions
    if not compiled:
        if loop.structure.parametric:
            check_against_baked(loop)
        return LoopFunctions(loop.chunk, loop.sample, loop.signal_vector, loop.signals, loop.extra)
    digest = loop.structure.digest
    names = ("rrarm_cl_chunk", "rrarm_cl_sample", "rrarm_cl_sig", "rrarm_cl_layout", "rrarm_cl_extra")
    lib = None
    if digest is not None:
        # The folder is named by the key and the record holds the whole digest: a library copied
        # in from another structure's folder (with or without its record) fails the check.
        lib = ccompile.find_library("closed_loop", digest[:24], LIBRARY, digest)
    if lib is not None:
        count("disk")
    else:
        _prepare_robot_functions([loop])
        digest, source, objects = _source(loop)
        lib = _compile(loop, digest, source, objects)
    _libraries[digest] = lib
    return LoopFunctions(*(ca.external(name, str(lib)) for name in names))


def _source(loop) -> tuple:
    """(digest, C, objects to link) of a loop whose library is not built: its graph (checked
    against the baked one), CasADi's C of it, and the robot functions it calls."""
    from rrarm.sim.closed_loop import LoopFunctions
    if loop.structure.parametric:
        check_against_baked(loop)          # once, when the structure's graph is built
    fns = LoopFunctions(loop.chunk, loop.sample, loop.signal_vector, loop.layout_function, loop.extra)
    # A continuous loop's chunk is a C loop over its step functions (rrarm.sim.chunk_driver); a
    # sampled-data loop's is CasADi's.
    generated, appended = loop.c_parts() if hasattr(loop, "c_parts") else (tuple(fns), "")
    cg = ca.CodeGenerator("rrarm_closed_loop.c")
    for f in generated:
        cg.add(f)
    source = cg.dump() + appended
    # The robot functions the loop calls are linked in: its library needs nothing else.
    objects = [o for folder, names in symbolic.calls_in(fns).items() for o in robot_code.objects(folder, names)]
    digest = loop.structure.digest
    if digest is None:
        import hashlib
        digest = "uncached-" + hashlib.sha256(source.encode()).hexdigest()
    return digest, source, objects


def _compile(loop, digest: str, source: str, objects) -> Path:
    from rrarm.sim.closed_loop import loop_flags
    count("compilations")
    what = describe(loop)
    ccompile.announce(what, ccompile.reason("closed_loop", digest[:24], "first use of this structure"), len(source))
    with ccompile.compiling(what):
        return ccompile.cached_library("closed_loop", digest[:24], LIBRARY, digest,
                                       written={"rrarm_closed_loop.c": source}, flags=loop_flags(source),
                                       objects=objects)


def prepare(loops) -> None:
    """Compile the libraries of ``loops`` (resolved by the caller or not) that are neither set up
    in this process nor on disk -- first the robot functions they call, all at once, then their
    own C, in parallel -- without loading them: a scenario of several controllers pays for the
    slowest build, not the sum.  A loop whose graph fails here is left to its run, which reports
    (or bakes) it; nothing is compiled without a compiler."""
    todo = []
    for loop in loops:
        loop = resolved(loop)
        d = loop.structure.digest
        if d is None or (d, True) in _loops or ccompile.find_library("closed_loop", d[:24], LIBRARY, d):
            continue
        todo.append(loop)
    if not todo:
        return
    try:
        ccompile.compiler()
    except ccompile.CompilerError:
        return
    _prepare_robot_functions(todo)
    jobs = []
    for loop in todo:
        try:
            jobs.append((loop, *_source(loop)))
        except Exception:
            continue
    with ThreadPoolExecutor(max(1, min(len(jobs), robot_code.jobs()))) as pool:
        for done in [pool.submit(_compile, *job) for job in jobs]:
            try:
                done.result()
            except ccompile.CompilerError:
                pass                       # the run reports it (and runs uncompiled)


def _prepare_robot_functions(loops) -> None:
    """Compile, all at once and in parallel, the robot functions the loops' graphs will call
    (found by building each graph once with every function inlined: milliseconds); building the
    real graphs then finds them compiled instead of compiling one after the other."""
    with symbolic.recording() as used:
        for loop in loops:
            try:
                probe = dataclasses.replace(loop)
                probe.ode, probe.signals
            except Exception:
                continue                       # the real build reports it
    symbolic.prepare(used)


def describe(loop) -> str:
    """'the closed loop of controller adaptive on puma560': what a build announces."""
    controller = getattr(type(loop.controller), "name", type(loop.controller).__name__)
    robot = getattr(loop.plant, "robot", None)
    where = robot.name if robot is not None else f"the {loop.plant.kind} plant"
    return f"the closed loop of controller {controller} on {where}"


def library(loop):
    """The path of the compiled library of loop's structure once set up (compiled()), else None."""
    return _libraries.get(resolved(loop).structure.digest)


def layout(loop) -> tuple:
    """((name, size), ...) of the logged signals and the names of the extra ones: from the loop
    already set up, else from its expression graph (nothing compiled)."""
    loop = resolved(loop)
    s = loop.structure
    found = _layouts.get(s.signal_digest) if s.signal_digest is not None else None
    if found is None and s.digest is not None and ccompile.find_library("closed_loop", s.digest[:24], LIBRARY, s.digest):
        found = functions(loop, compiled=True).layout       # a fresh process: load, build nothing
    if found is None:
        try:
            # On a copy, with every robot function inlined: sizes only, nothing compiled.
            with symbolic.recording():
                probe = dataclasses.replace(loop)
                f, extra = probe.signals, tuple(probe._logged[4])
        except Exception:
            if not s.parametric:
                raise
            _unparametric.add(s.digest)          # as in functions(): the law failed on symbols
            return layout(loop)
        found = (tuple((f.name_out(i), f.numel_out(i)) for i in range(f.n_out())), extra)
        if s.signal_digest is not None:
            _layouts[s.signal_digest] = found
    return found
