"""Run a compiled closed loop over a horizon, in chunks (bounded memory, a moving progress bar),
with timed events and divergence detection.  Python runs once per chunk, never per step."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .ccompile import CompilerError, warn_no_compiler
from .closed_loop import ClosedLoop, buffered
from .result import SimResult


class SimulationDiverged(RuntimeError):
    """The state became NaN/Inf or left the bound; ``time`` is the first sample where it did."""

    def __init__(self, time: float, reason: str):
        super().__init__(f"simulation diverged at t = {time:.4g} s: {reason}")
        self.time, self.reason = time, reason


@dataclass(frozen=True)
class ParameterEvent:
    """At ``time`` the plant's true parameter vector becomes ``p`` (e.g. a payload is grasped)."""

    time: float
    p: tuple
    label: str = "event"


def simulate(plant, controller, reference, t_final: float, dt: float = 1e-3, output_dt: float = 1e-2,
             events: tuple = (), tau_max=None, state_bound: float = 1e6, progress: bool = False,
             compiled: bool = True, samples_per_chunk: int = 500, name: str = "run") -> SimResult:
    """Simulate the closed loop from t = 0 to t_final with fixed-step RK4 of step dt, storing one
    sample every output_dt.  Event times must be multiples of output_dt."""
    if not (dt > 0 and output_dt >= dt and t_final >= output_dt):
        raise ValueError(f"need dt > 0, output_dt >= dt and t_final >= output_dt; got {dt}, {output_dt}, {t_final}")
    k = round(output_dt / dt)
    if not math.isclose(k * dt, output_dt, rel_tol=1e-9):
        raise ValueError(f"output_dt = {output_dt} must be a multiple of dt = {dt}")
    n_samples = round(t_final / output_dt)
    if not math.isclose(n_samples * output_dt, t_final, rel_tol=1e-9):
        raise ValueError(f"t_final = {t_final} must be a multiple of output_dt = {output_dt}")
    loop = ClosedLoop(plant, controller, reference, dt=dt, steps_per_sample=k,
                      samples_per_chunk=min(samples_per_chunk, n_samples),
                      tau_max=None if tau_max is None else tuple(np.broadcast_to(tau_max, (2,))))
    fns = _functions(loop, compiled)
    chunk, sample = buffered(fns.chunk), buffered(fns.sample)
    stops = {}
    for ev in events:
        i = round(ev.time / output_dt)
        if not math.isclose(i * output_dt, ev.time, abs_tol=1e-9) or not 0 <= i < n_samples:
            raise ValueError(f"event time {ev.time} must be a multiple of output_dt = {output_dt} within [0, {t_final})")
        stops[i] = ev

    # Row i of Z is z at sample i: a block of M rows is the (nz, M) column-major output of a chunk.
    M = loop.samples_per_chunk
    Z = np.empty((n_samples + 1, loop.nz))
    Z[0] = loop.initial()
    p_slice = slice(loop.nx + 1, loop.nz)
    i = 0
    with _progress(progress, n_samples, name) as advance:
        while i < n_samples:
            if i in stops:
                # From the event time on (its own sample included) the plant has the new parameters.
                Z[i, p_slice] = stops[i].p
            stop = min([n_samples, *[s for s in stops if s > i]])
            if stop - i >= M:
                chunk(Z[i], Z[i + 1:i + 1 + M])
                k = M
            else:
                for j in range(i, stop):
                    sample(Z[j], Z[j + 1])
                k = stop - i
            _check(Z[i + 1:i + 1 + k, : loop.nx], (i + 1 + np.arange(k)) * output_dt, state_bound)
            i += k
            advance(k)
    S = _signals(loop, fns, Z)
    result = SimResult.from_states(loop, Z, S, name=name, events=tuple(events))
    result.meta.update(reference=reference, t_final=float(t_final), output_dt=float(output_dt))
    return result


def _signals(loop: ClosedLoop, fns, Z: np.ndarray) -> np.ndarray:
    """(N, n_sig) logged signals at every stored sample, a chunk at a time."""
    n_sig = sum(size for _, size in loop.signal_layout)
    S = np.empty((Z.shape[0], n_sig))
    block, single = buffered(fns.signal_chunk), buffered(fns.signal_vector)
    M, i = loop.samples_per_chunk, 0
    while i + M <= Z.shape[0]:
        block(Z[i:i + M], S[i:i + M])
        i += M
    for j in range(i, Z.shape[0]):
        single(Z[j], S[j])
    return S


def _functions(loop: ClosedLoop, compiled: bool):
    if compiled:
        try:
            return loop.compiled()
        except CompilerError as exc:
            warn_no_compiler(str(exc).splitlines()[0])
    return loop.functions()


def _check(X: np.ndarray, t: np.ndarray, bound: float) -> None:
    """X: (k, nx) states at the times t; raise at the first sample that is not finite or not
    inside the bound."""
    if np.abs(X).max() <= bound:          # the common case, one pass (NaN compares False)
        return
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
        from rich.progress import BarColumn, Progress, TimeRemainingColumn, TextColumn
        self.bar = Progress(TextColumn(f"[bold]{self.name}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                            TimeRemainingColumn(), transient=True)
        self.bar.__enter__()
        task = self.bar.add_task(self.name, total=self.total)
        return lambda n: self.bar.advance(task, n)

    def __exit__(self, *exc):
        if self.show:
            self.bar.__exit__(*exc)
        return False
