"""N runs of one closed-loop structure at once: each chunk of all N runs in one pass over the
compiled library (its functions called through ctypes, rrarm.sim.native_loop; without a compiler
CasADi's ``Function.map(N, "thread", n_threads)``), the runs split among ``n_threads`` threads,
so N runs cost about N times one run's compiled work, divided among the threads, and one run's
Python per chunk.

    results = simulate_batch(plant, [SlotineLi(K_D=..., ...), ...], reference, t_final=400.0)
    results[i]     SimResult, or the SimulationDiverged of run i (the others are not affected)

plant, controller and reference may each be one object (shared) or a sequence of N; the runs
must differ only in numbers (rrarm.sim.twin: gains, beliefs, amplitudes, the plant's parameters
and initial state), i.e. share one structure.  Events: one tuple for all runs, or one per run;
their p may differ between the runs, their times may not.
"""
from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np

from rrarm.model.ccompile import CompilerError, warn_no_compiler
from rrarm.sim import arguments, grid, limits, loop_cache
from rrarm.sim.closed_loop import ClosedLoop, buffered
from rrarm.sim.simulate import SimulationDiverged, _per_joint, _Run, check_options, simulate

_MAPPED: OrderedDict = OrderedDict()      # (digest, compiled, N, threads) -> (chunk map, sample map)
MAPPED_KEPT = 16


def _many(value, n_hint=None) -> list | None:
    """value as a list of runs, or None when it is one object shared by all runs."""
    if isinstance(value, Sequence) and not isinstance(value, (str, bytes)) and not dataclasses.is_dataclass(value):
        return list(value)
    return None


def _per_run(events) -> bool:
    """Whether events is one tuple of events per run (else one tuple shared by all runs)."""
    return isinstance(events, (tuple, list)) and bool(events) and isinstance(events[0], (tuple, list))


def _event_sets(events, N: int) -> list:
    """One tuple of events per run: a flat tuple of ParameterEvent is shared."""
    if not isinstance(events, (tuple, list)):
        raise ValueError(f"events must be a tuple of ParameterEvent (or one tuple per run), "
                         f"got {type(events).__name__}")
    events = tuple(events)
    if not _per_run(events):
        return [events] * N
    if len(events) != N:
        raise ValueError(f"events: one tuple of events per run ({N} runs), got {len(events)}")
    return [tuple(e) for e in events]


def simulate_batch(plant, controllers, reference, t_final: float, dt: float = 1e-3, output_dt: float = 1e-2,
                   events=(), tau_max=None, state_bound: float = 1e6, n_threads: int = 1, compiled: bool = True,
                   samples_per_chunk: int = 500, name: str = "run",
                   max_memory_mb: float = limits.MAX_MEMORY_MB) -> list:
    """Simulate N runs as rrarm.sim.simulate.simulate does one: [SimResult | SimulationDiverged].

    plant, controllers, reference: each one object shared by all runs or a sequence of N (at
    least one of them a sequence); events: one tuple of ParameterEvent for all runs, or one tuple
    per run (same times, their p may differ); n_threads: threads the runs are split among (>= 1).
    Runs named ``name[i]``.  A run that diverges is reported by its SimulationDiverged (its own
    time) and the others go on.  Every argument is checked as simulate() checks it, a ValueError
    naming it (``controllers[3]: ...``, ``events[1][0].p: ...``); the batch also refuses runs of
    different structures, and events whose times differ between the runs.  Runs of a controller
    whose law keeps its numbers baked in (rrarm.sim.twin) are simulated one at a time."""
    lists = {"plant": _many(plant), "controllers": _many(controllers), "reference": _many(reference)}
    sizes = {k: len(v) for k, v in lists.items() if v is not None}
    if not sizes:
        raise ValueError("controllers: give a sequence of controllers (or of plants or references), one per run")
    N = max(sizes.values())
    for key, size in sizes.items():
        if size != N or size == 0:
            raise ValueError(f"{key}: {size} entries, but the batch has {N} runs")
    plants = lists["plant"] or [plant] * N
    ctrls = lists["controllers"] or [controllers] * N
    refs = lists["reference"] or [reference] * N
    event_sets = _event_sets(events, N)
    n_threads = arguments.count("n_threads", n_threads)

    k, n_samples = grid.check_grid(t_final, dt, output_dt)
    check_options(samples_per_chunk=samples_per_chunk, state_bound=state_bound, progress=False,
                  compiled=compiled, name=name)
    limits.check_steps(t_final * N, dt)
    for r in refs:
        limits.check_reference(r, dt, t_final)
    budget = limits.positive_megabytes(max_memory_mb)
    lim = None if tau_max is None else _per_joint(tau_max, plants[0].n)
    loops = []
    for i, (p, c, r) in enumerate(zip(plants, ctrls, refs)):
        try:
            loops.append(ClosedLoop(p, c, r, dt=dt, steps_per_sample=k,
                                    samples_per_chunk=min(samples_per_chunk, n_samples), tau_max=lim).resolved())
        except ValueError as exc:
            # Which run's part does not fit: 'controllers[3]: it is for 3 joints ...'.
            which = {"plant": "plant", "controller": "controllers", "reference": "reference"}
            head, _, rest = str(exc).partition(": ")
            key = which.get(head)
            raise ValueError(f"{key}[{i}]: {rest}" if key and lists[key] is not None else str(exc)) from None
    per_run = _per_run(events)
    event_sets = [arguments.check_events(evs, p, f"events[{i}]" if per_run else "events")
                  for i, (evs, p) in enumerate(zip(event_sets, plants))]
    limits.check_memory(N * (n_samples + 1), loops[0].stored_columns, budget, "t_final", "raise max_memory_mb")
    digest = loops[0].structure.digest
    for i, loop in enumerate(loops):
        if loop.structure.digest != digest or digest is None:
            if any(lp.structure.constants or not lp.structure.parametric for lp in loops):
                return _one_at_a_time(plants, ctrls, refs, event_sets, t_final, dt, output_dt, tau_max, state_bound,
                                      compiled, samples_per_chunk, name, max_memory_mb)
            raise ValueError(f"controllers[{i}]: run {i} is not the structure of run 0 (the runs of a batch may "
                             "differ in numbers only: gains, beliefs, amplitudes, plant parameters)")
    stops = _stops(event_sets, output_dt, t_final)

    fns, is_compiled = _functions(loops[0], compiled)
    loops = [loop.resolved() for loop in loops]
    if any(loop.structure.digest != loops[0].structure.digest for loop in loops):
        # The law failed on symbols while building: its runs now have a structure per number set.
        return _one_at_a_time(plants, ctrls, refs, event_sets, t_final, dt, output_dt, tau_max, state_bound,
                              compiled, samples_per_chunk, name, max_memory_mb)
    lib = loop_cache.library(loops[0]) if is_compiled else None
    with _Calls(loops[0], fns, lib, N, n_threads) as calls:
        return _run(loops, fns, calls, event_sets, stops, n_samples, output_dt, state_bound, name, t_final)


def _stops(event_sets, output_dt, t_final) -> list:
    """The sample indices of the events, shared by all runs (else ValueError)."""
    first = [grid.event_sample(ev.time, output_dt, t_final) for ev in event_sets[0]]
    for i, evs in enumerate(event_sets):
        if [grid.event_sample(ev.time, output_dt, t_final) for ev in evs] != first:
            raise ValueError(f"events[{i}]: the runs of a batch must share their event times (their p may differ)")
    return first


def _functions(loop, compiled: bool):
    if compiled:
        try:
            return loop.compiled(), True
        except CompilerError as exc:
            warn_no_compiler(str(exc).splitlines()[0])
    return loop.functions(), False


def _mapped(digest, is_compiled, fns, N: int, n_threads: int):
    key = (digest, is_compiled, N, n_threads)
    found = _MAPPED.get(key)
    if found is None:
        mode = "thread" if n_threads > 1 else "serial"
        found = (fns.chunk.map(N, mode, n_threads) if n_threads > 1 else fns.chunk.map(N),
                 fns.sample.map(N, mode, n_threads) if n_threads > 1 else fns.sample.map(N))
        _MAPPED[key] = found
        while len(_MAPPED) > MAPPED_KEPT:
            _MAPPED.popitem(last=False)
    return found


class _Calls:
    """chunk(Z0, W, OUT, SIG) and sample(Z0, W, S_out, sig) over the N runs (rows).  Compiled: the library's
    functions through ctypes (rrarm.sim.native_loop), the runs split into n_threads groups, one
    Python thread each (the lock is released inside the C).  Uncompiled: CasADi's map of the
    loop's functions over the N runs ("thread" map with n_threads)."""

    def __init__(self, loop, fns, lib, N: int, n_threads: int):
        self.N, self.pool = N, None
        if lib is None:
            self.native = None
            chunk_map, sample_map = _mapped(loop.structure.digest, False, fns, N, n_threads)
            self.chunk_map, self.sample_map = buffered(chunk_map), buffered(sample_map)
            return
        from rrarm.sim.native_loop import NativeCall
        n = min(n_threads, N)
        bounds = [round(k * N / n) for k in range(n + 1)]
        self.groups = list(zip(bounds[:-1], bounds[1:]))
        self.native = [(NativeCall(lib, "rrarm_cl_chunk", 2, 2), NativeCall(lib, "rrarm_cl_sample", 2, 2))
                       for _ in self.groups]

    def __enter__(self):
        if self.native is not None and len(self.groups) > 1:
            from concurrent.futures import ThreadPoolExecutor
            self.pool = ThreadPoolExecutor(len(self.groups), thread_name_prefix="rrarm-batch")
        return self

    def __exit__(self, *exc):
        if self.pool is not None:
            self.pool.shutdown()
        return False

    def _each(self, which: int, Z0, W, OUT, SIG) -> None:
        def group(g):
            f = self.native[g][which]
            for r in range(*self.groups[g]):
                f(Z0[r], W[r], OUT[r], SIG[r])
        if self.pool is None:
            for g in range(len(self.groups)):
                group(g)
        else:
            for done in [self.pool.submit(group, g) for g in range(len(self.groups))]:
                done.result()

    def chunk(self, Z0, W, OUT, SIG) -> None:
        """OUT (N, M, nz) the samples, SIG (N, M, n_sig) the signals of the states they start from."""
        if self.native is None:
            self.chunk_map(Z0, W, OUT, SIG)
        else:
            self._each(0, Z0, W, OUT, SIG)

    def sample(self, Z0, W, S_out, sig) -> None:
        if self.native is None:
            self.sample_map(Z0, W, S_out, sig)
        else:
            self._each(1, Z0, W, S_out, sig)


def _run(loops, fns, calls, event_sets, stops, n_samples, output_dt, state_bound, name, t_final):
    N, loop0 = len(loops), loops[0]
    M, nz, nx = loop0.samples_per_chunk, loop0.nz, loop0.nx
    W = np.ascontiguousarray(np.stack([loop.w for loop in loops])) if loop0.nw else np.zeros((N, 0))
    chunk, sample = calls.chunk, calls.sample
    # One run's samples each, as simulate() keeps them (rrarm.sim.simulate._Run); the mapped calls
    # read and write contiguous (N, nz) and (N, M, nz) buffers, copied from and into the runs.
    runs = [_Run(loop, fns, n_samples, np.ascontiguousarray(loop.w)) for loop in loops]
    n_sig = runs[0].S.shape[1]
    Z0, OUT, S_out = np.empty((N, nz)), np.empty((N, M, nz)), np.empty((N, nz))
    SIG, sig = np.empty((N, M, n_sig)), np.empty((N, n_sig))
    results: list = [None] * N
    p_slice = slice(nx + 1, nz)
    stop_at = sorted(set(stops))

    i = 0
    while i < n_samples:
        if i in stops:
            j_ev = len(stops) - 1 - stops[::-1].index(i)     # the last event on this sample, as simulate()
            for r, run in enumerate(runs):
                run.Z[i, p_slice] = event_sets[r][j_ev].p
        later = [s for s in stop_at if s > i]
        stop = later[0] if later else n_samples
        for r, run in enumerate(runs):
            Z0[r] = run.Z[i]
        if stop - i >= M:
            chunk(Z0, W, OUT, SIG)
            for r, run in enumerate(runs):
                run.Z[i + 1:i + 1 + M], run.S[i:i + M] = OUT[r], SIG[r]
            k = M
        else:
            k = stop - i
            for j in range(i, i + k):
                sample(Z0, W, S_out, sig)
                for r, run in enumerate(runs):
                    run.Z[j + 1], run.S[j] = S_out[r], sig[r]
                Z0[:] = S_out
        for r, run in enumerate(runs):
            if results[r] is None:            # a diverged run keeps stepping (its numbers are harmless)
                try:
                    run.check(i, k, output_dt, state_bound)
                except SimulationDiverged as exc:
                    results[r] = SimulationDiverged(exc.time, exc.reason, where=f"{name}[{r}]")
        i += k
    for r in range(N):
        if results[r] is None:
            result = runs[r].result(f"{name}[{r}]", event_sets[r])
            result.meta.update(reference=loops[r].reference, plant_model=loops[r].plant, t_final=float(t_final),
                               output_dt=float(output_dt))
            results[r] = result
    return results


def _one_at_a_time(plants, ctrls, refs, event_sets, t_final, dt, output_dt, tau_max, state_bound, compiled,
                   samples_per_chunk, name, max_memory_mb) -> list:
    out = []
    for r, (p, c, ref) in enumerate(zip(plants, ctrls, refs)):
        try:
            out.append(simulate(p, c, ref, t_final=t_final, dt=dt, output_dt=output_dt, events=event_sets[r],
                                tau_max=tau_max, state_bound=state_bound, compiled=compiled,
                                samples_per_chunk=samples_per_chunk, name=f"{name}[{r}]",
                                max_memory_mb=max_memory_mb))
        except SimulationDiverged as exc:
            out.append(SimulationDiverged(exc.time, exc.reason, where=f"{name}[{r}]"))
    return out
