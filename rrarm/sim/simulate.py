"""Run a compiled closed loop over a horizon, in chunks (bounded memory, a moving progress bar),
with timed events and divergence detection.  Python runs once per chunk, never per step."""
from __future__ import annotations

import bisect
import dataclasses
from dataclasses import dataclass

import numpy as np

from rrarm.sim import grid, limits
from rrarm.model.ccompile import CompilerError, warn_no_compiler
from rrarm.sim.closed_loop import ClosedLoop, buffered
from rrarm.sim.result import SimResult


class SimulationDiverged(RuntimeError):
    """The state became NaN/Inf or left the bound; ``time`` is the first sample where it did;
    ``where`` names the run of a scenario that did ('compare.pid'; '' for a single run)."""

    def __init__(self, time: float, reason: str, where: str = ""):
        text = f"simulation diverged at t = {time:.4g} s: {reason}"
        super().__init__(f"{where}: {text}" if where else text)
        self.time, self.reason, self.where = time, reason, where


@dataclass(frozen=True)
class ParameterEvent:
    """At ``time`` the plant's true parameter vector becomes ``p`` (e.g. a payload is grasped)."""

    time: float
    p: tuple
    label: str = "event"


def simulate(plant, controller, reference, t_final: float, dt: float = 1e-3, output_dt: float = 1e-2,
             events: tuple = (), tau_max=None, state_bound: float = 1e6, progress: bool = False,
             compiled: bool = True, samples_per_chunk: int = 500, name: str = "run",
             max_memory_mb: float = limits.MAX_MEMORY_MB, parametric: bool = True) -> SimResult:
    """Simulate the closed loop from t = 0 to t_final with fixed-step RK4 of step dt, storing one
    sample every output_dt.  Event times must be multiples of output_dt.

    Refused up front, with a ValueError naming the argument (rrarm.sim.limits): more than
    MAX_RK4_STEPS steps, a reference time scale shorter than MIN_STEPS_PER_PERIOD steps, and
    stored samples over max_memory_mb (default 2048 MB).  Memory: the result's arrays and one
    chunk of states and signals, nothing else that grows with the number of samples.

    The compiled loop is shared by every run of the same structure (rrarm.sim.loop_cache): a
    changed gain, belief, reference amplitude, torque limit or initial state does not recompile.
    parametric=False bakes every number into the code instead (one loop per set of numbers: the
    old behaviour, kept to check the shared loop against)."""
    k, n_samples = grid.check_grid(t_final, dt, output_dt)    # the one check of the grid (rrarm.sim.grid)
    limits.check_steps(t_final, dt)
    limits.check_reference(reference, dt, t_final)
    budget = limits.positive_megabytes(max_memory_mb)
    loop = closed_loop(plant, controller, reference, t_final, dt, output_dt, tau_max, samples_per_chunk, parametric)
    limits.check_memory(n_samples + 1, loop.stored_columns, budget, "t_final", "raise max_memory_mb")
    stops = {}
    for ev in events:
        stops[grid.event_sample(ev.time, output_dt, t_final)] = ev
    stop_at = sorted(stops)
    fns = _functions(loop, compiled)
    loop = loop.resolved()           # baked-in numbers if the law just failed on symbols
    chunk, sample = buffered(fns.chunk), buffered(fns.sample)
    w = np.ascontiguousarray(loop.w)

    # Z holds the samples not stored yet: row 0 is z at sample i0, rows 1..j the j samples after
    # it, each chunk written in place (a block of M rows is the (nz, M) column-major output of a
    # chunk).  When the block is full (STAGE_BYTES) and at the end, it is checked and goes into
    # the result (_Store): Python runs once per block, not per chunk, and all of z is never held
    # beside the result.
    M = loop.samples_per_chunk
    stage = _Stage(loop, M, n_samples)
    stage.Z[0] = loop.initial()
    store = _Store(loop, fns, n_samples + 1, name, tuple(events), w)
    p_slice = slice(loop.nx + 1, loop.nz)
    i = 0
    with _progress(progress, n_samples, name) as advance:
        while i < n_samples:
            if i in stops:
                # From the event time on (its own sample included) the plant has the new parameters.
                stage.Z[stage.j, p_slice] = stops[i].p
            later = bisect.bisect_right(stop_at, i)
            stop = stop_at[later] if later < len(stop_at) else n_samples
            if stage.full(M):
                stage.flush(store, output_dt, state_bound)
            Z, j = stage.Z, stage.j
            if stop - i >= M:
                chunk(Z[j], w, Z[j + 1:j + 1 + M])
                k = M
            else:
                k = min(stop - i, len(Z) - 1 - j)
                for r in range(j, j + k):
                    sample(Z[r], w, Z[r + 1])
            stage.j += k
            i += k
            advance(k)
    stage.flush(store, output_dt, state_bound, last=True)
    result = store.result()
    result.meta.update(reference=reference, t_final=float(t_final), output_dt=float(output_dt))
    return result


def closed_loop(plant, controller, reference, t_final: float, dt: float = 1e-3, output_dt: float = 1e-2,
                tau_max=None, samples_per_chunk: int = 500, parametric: bool = True) -> ClosedLoop:
    """The (resolved) ClosedLoop that simulate() runs for these arguments: one compiled loop per
    structure (rrarm.sim.loop_cache) -- a run that changes only numbers (gains, belief, reference
    amplitudes, torque limits) reuses it, with its numbers as input w."""
    k, n_samples = grid.check_grid(t_final, dt, output_dt)
    return ClosedLoop(plant, controller, reference, dt=dt, steps_per_sample=k,
                      samples_per_chunk=min(samples_per_chunk, n_samples),
                      tau_max=None if tau_max is None else _per_joint(tau_max, plant.n),
                      parametric=parametric).resolved()


# What the samples computed but not stored yet may take (z and the logged signals): Python runs
# once per block of that size instead of once per chunk (at least one chunk; MRAC on rr: 2, PD: 3), and
# the memory of a run stays its result plus one such block (tests/scenarios/test_scenario_limits.py).
STAGE_BYTES = 320 * 1024


def stage_rows(M: int, n_samples: int, columns: int) -> int:
    """Rows after row 0 of the stage: whole chunks (at least one) of `columns` float64 values
    within STAGE_BYTES, no more than the run needs."""
    fit = STAGE_BYTES // (8 * max(1, columns)) // M
    return min(max(1, fit), -(-n_samples // M)) * M


class _Stage:
    """The samples computed but not stored yet: Z[0] is sample i0 (stored with the block),
    Z[1..j] the samples after it."""

    def __init__(self, loop, M: int, n_samples: int):
        self.loop, self.M = loop, M
        self.Z = np.empty((stage_rows(M, n_samples, loop.stored_columns) + 1, loop.nz))
        self.i0, self.j = 0, 0

    def full(self, M: int) -> bool:
        return self.j + M > len(self.Z) - 1

    def flush(self, store, output_dt: float, state_bound: float, last: bool = False) -> None:
        """Check and store samples i0 .. i0 + j - 1 (and the last one, i0 + j, at the end: until
        then it may still get an event's parameters)."""
        j = self.j
        if j:
            _check(self.Z[1:1 + j], (self.i0 + 1 + np.arange(j)) * output_dt, state_bound, self.loop.nx)
        store.put(self.i0, self.Z[:j + 1] if last else self.Z[:j])
        self.Z[0] = self.Z[j]
        self.i0 += j
        self.j = 0


def _per_joint(tau_max, n: int) -> tuple:
    """A torque limit for each of the plant's n joints (a scalar applies to all)."""
    a = np.atleast_1d(np.asarray(tau_max, float))
    if a.shape not in ((1,), (n,)):
        raise ValueError(f"tau_max must be a number or {n} numbers (one per joint), got {a.size}")
    return tuple(np.broadcast_to(a, (n,)))


class _Store:
    """The SimResult of a run, filled a block of samples at a time: SimResult.from_states on each
    block (it owns the layout of z and of the signals) is copied into arrays of all N samples,
    allocated at the first block -- every ndarray field, and every ndarray of a dict field."""

    def __init__(self, loop: ClosedLoop, fns, n: int, name: str, events: tuple, w: np.ndarray):
        self.loop, self.n, self.name, self.events, self.w = loop, n, name, events, w
        self.block, self.single = buffered(fns.signal_chunk), buffered(fns.signal_vector)
        rows = stage_rows(loop.samples_per_chunk, n - 1, loop.stored_columns) + 1
        self.S = np.empty((rows, sum(size for _, size in loop.signal_layout)))
        self.first, self.full, self.whole = None, {}, False

    def put(self, i: int, Z: np.ndarray) -> None:
        if Z.shape[0] == 0:
            return
        S = self.S[: Z.shape[0]]
        _signals(self.loop, self.block, self.single, Z, self.w, S)
        part = SimResult.from_states(self.loop, Z, S, name=self.name, events=self.events)
        if i == 0 and Z.shape[0] == self.n:
            # A short run in one block: its arrays are the result's (from_states copied them out
            # of Z; the signals are views of S, which nothing writes again).
            self.first, self.whole = part, True
            return
        if self.first is None:
            self.first = part
            self.full = {key: np.empty((self.n, *a.shape[1:]), a.dtype) for key, a in _arrays(part)}
        for key, a in _arrays(part):
            self.full[key][i:i + Z.shape[0]] = a

    def result(self) -> SimResult:
        if self.whole:
            return self.first
        fields = {}
        for (f, sub), a in self.full.items():
            if sub is None:
                fields[f] = a
            else:
                fields.setdefault(f, {})[sub] = a
        return dataclasses.replace(self.first, **fields)


def _arrays(result: SimResult):
    """((field, None), array) and ((field, key), array) of the per-sample arrays of a SimResult."""
    for f in dataclasses.fields(result):
        v = getattr(result, f.name)
        if isinstance(v, np.ndarray):
            yield (f.name, None), v
        elif isinstance(v, dict) and v and all(isinstance(a, np.ndarray) for a in v.values()):
            for key, a in v.items():
                yield (f.name, key), a


def _signals(loop: ClosedLoop, block, single, Z: np.ndarray, w: np.ndarray, S: np.ndarray) -> None:
    """S (k, n_sig) = the logged signals of the k states Z (k, nz): one call per whole chunk of rows."""
    M, k = loop.samples_per_chunk, Z.shape[0]
    whole = k - k % M
    for r in range(0, whole, M):
        block(Z[r:r + M], w, S[r:r + M])
    for r in range(whole, k):
        single(Z[r], w, S[r])


def _functions(loop: ClosedLoop, compiled: bool):
    if compiled:
        try:
            return loop.compiled()
        except CompilerError as exc:
            warn_no_compiler(str(exc).splitlines()[0])
    return loop.functions()


def _check(X: np.ndarray, t: np.ndarray, bound: float, nx: int | None = None) -> None:
    """X: (k, nx) states at the times t (or whole rows of z, of which the first nx are the
    states); raise at the first sample that is not finite or not inside the bound."""
    # The common case first: min and max of the contiguous rows (the step counter and the plant
    # parameters inside the bound too), no temporary; NaN compares False.
    if X.size == 0 or (X.max() <= bound and X.min() >= -bound):
        return
    X = X[:, :nx]
    finite = np.isfinite(X).all(axis=1)
    inside = finite & (np.abs(np.where(np.isfinite(X), X, 0)).max(axis=1) <= bound)
    if not inside.all():
        j = int(np.argmin(inside))
        reason = "state is NaN/Inf" if not finite[j] else f"|state| exceeded the bound {bound:g}"
        raise SimulationDiverged(float(t[j]), reason)


class _progress:
    """A rich progress bar over samples, or nothing."""

    def __init__(self, show: bool, total: int, name: str):
        self.show, self.total, self.name = show, total, name

    def __enter__(self):
        if not self.show:
            return lambda n: None
        from rich.markup import escape
        from rich.progress import BarColumn, Progress, TimeRemainingColumn, TextColumn
        # The name comes from the scenario file: text, never markup.
        self.bar = Progress(TextColumn(f"[bold]{escape(self.name)}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                            TimeRemainingColumn(), transient=True)
        self.bar.__enter__()
        task = self.bar.add_task(self.name, total=self.total)
        return lambda n: self.bar.advance(task, n)

    def __exit__(self, *exc):
        if self.show:
            self.bar.__exit__(*exc)
        return False
