"""Run a compiled closed loop over a horizon, in chunks (bounded memory, a moving progress bar),
with timed events and divergence detection.  Python runs once per chunk, never per step."""
from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from rrarm.sim import arguments, grid, limits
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
             max_memory_mb: float = limits.MAX_MEMORY_MB, parametric: bool = True, control=None) -> SimResult:
    """Simulate the closed loop from t = 0 to t_final with fixed-step RK4 of step dt, storing one
    sample every output_dt; returns a SimResult (t, q, qd, tau, xc, desired, to_pandas(), ...).

    plant: rrarm.sim.plants (ArmPlant(robot) for any Robot, LinearPlant, ...), the truth;
    controller: a law of rrarm.control, for as many joints as the plant (its belief, `model`, may
    be another parameter set or another robot of that size); reference: rrarm.sim.references;
    events: ParameterEvent(time, p) -- at `time` (a multiple of output_dt) the plant's parameter
    vector becomes p (a payload: plant.payload_vector); tau_max: torque saturation, a number or
    one per joint, None for none; state_bound: |state| beyond it is divergence
    (SimulationDiverged, with the time); samples_per_chunk: output samples per compiled call.

    Every argument is checked before any work, a ValueError naming it (rrarm.sim.arguments,
    rrarm.sim.grid, rrarm.sim.limits): a grid that does not fit (output_dt a multiple of dt),
    a chunk size below 1, a controller or reference for another number of joints, an event's p of
    the wrong length or not physical (rrarm.model.physical), a non-positive tau_max or
    state_bound, more than MAX_RK4_STEPS steps, a reference time scale shorter than
    MIN_STEPS_PER_PERIOD steps, stored samples over max_memory_mb (default 2048 MB).  Memory: the
    result's arrays (views of the states and signals as computed), nothing else that grows with
    the number of samples.

    The compiled loop is shared by every run of the same structure (rrarm.sim.loop_cache): a
    changed gain, belief, reference amplitude, torque limit or initial state does not recompile.
    parametric=False bakes every number into the code instead (one loop per set of numbers: the
    old behaviour, kept to check the shared loop against).

    control: a rrarm.sim.sampling.Sampling -- a sampled-data run (rrarm.sim.sampled, docs/sampled.md):
    the controller at `control.rate` on delayed, noisy, quantised sensors, its torque held and
    limited by `control.saturation` (tau_max is then refused); None: the continuous loop."""
    k, n_samples = grid.check_grid(t_final, dt, output_dt)    # the one check of the grid (rrarm.sim.grid)
    check_options(samples_per_chunk=samples_per_chunk, state_bound=state_bound, progress=progress,
                  compiled=compiled, name=name, parametric=parametric)
    limits.check_steps(t_final, dt)
    limits.check_reference(reference, dt, t_final)
    budget = limits.positive_megabytes(max_memory_mb)
    if getattr(plant, "engine", None) == "mujoco":
        # MuJoCo steps the plant through its bindings, the compiled controller once per period.
        from rrarm.sim.mujoco_run import simulate_mujoco
        result = simulate_mujoco(plant, controller, reference, t_final, dt, output_dt, n_samples, control=control,
                                 events=events, tau_max=tau_max, state_bound=state_bound, name=name,
                                 compiled=compiled)
        result.meta.update(reference=reference, plant_model=plant, t_final=float(t_final), output_dt=float(output_dt))
        return result
    loop = closed_loop(plant, controller, reference, t_final, dt, output_dt, tau_max, samples_per_chunk, parametric,
                       control)
    events = arguments.check_events(events, plant)
    limits.check_memory(n_samples + 1, loop.stored_columns, budget, "t_final", "raise max_memory_mb")
    stops = {}
    for ev in events:
        stops[grid.event_sample(ev.time, output_dt, t_final)] = ev
    stop_at = sorted(stops)
    fns = _functions(loop, compiled)
    loop = loop.resolved()           # baked-in numbers if the law just failed on symbols
    chunk, sample = buffered(fns.chunk), buffered(fns.sample)
    w = np.ascontiguousarray(loop.w)
    feed = getattr(loop, "feed", _nothing)     # a sampled-data loop's noise, per chunk (rrarm.sim.sampled)

    # Every sample is computed in place into the run's own arrays (_Run): a chunk writes its M
    # samples as rows i+1..i+M of Z (a block of M rows is the (nz, M) column-major output of a
    # chunk) and the signals of rows i..i+M-1 into S (logged by the first RK4 stage of each
    # sample), then the new rows are checked; the SimResult's arrays are views of Z and S.
    # Python runs once per chunk.
    M = loop.samples_per_chunk
    run = _Run(loop, fns, n_samples, w)
    Z, S = run.Z, run.S
    p_slice = slice(loop.nx + 1, loop.nx + 1 + loop.n_p)    # a sampled-data loop's sensor buffer follows p
    i = 0
    with _progress(progress, n_samples, name) as advance:
        while i < n_samples:
            if i in stops:
                # From the event time on (its own sample included) the plant has the new parameters.
                Z[i, p_slice] = stops[i].p
            later = bisect.bisect_right(stop_at, i)
            stop = stop_at[later] if later < len(stop_at) else n_samples
            if stop - i >= M:
                chunk(Z[i], w, *feed(i, M), Z[i + 1:i + 1 + M], S[i:i + M])
                k = M
            else:
                k = stop - i
                for r in range(i, i + k):
                    sample(Z[r], w, *feed(r, 1), Z[r + 1], S[r])
            run.check(i, k, output_dt, state_bound)
            i += k
            advance(k)
    result = run.result(name, tuple(events))
    # The reference and the plant themselves, for the figures (r of a pulse train, a wall's place).
    result.meta.update(reference=reference, plant_model=plant, t_final=float(t_final), output_dt=float(output_dt))
    if control is not None:
        result.meta["control"] = loop.sampling.describe()
    return result


def _nothing(i: int, count: int) -> tuple:
    return ()


def closed_loop(plant, controller, reference, t_final: float, dt: float = 1e-3, output_dt: float = 1e-2,
                tau_max=None, samples_per_chunk: int = 500, parametric: bool = True, control=None):
    """The (resolved) loop that simulate() runs for these arguments: one compiled loop per
    structure (rrarm.sim.loop_cache) -- a run that changes only numbers (gains, belief, reference
    amplitudes, torque limits) reuses it, with its numbers as input w.  The continuous ClosedLoop,
    or the sampled-data SampledLoop when `control` (a Sampling) is given."""
    k, n_samples = grid.check_grid(t_final, dt, output_dt)
    samples_per_chunk = min(samples_per_chunk, n_samples)
    if control is None:
        return ClosedLoop(plant, controller, reference, dt=dt, steps_per_sample=k, samples_per_chunk=samples_per_chunk,
                          tau_max=None if tau_max is None else _per_joint(tau_max, plant.n),
                          parametric=parametric).resolved()
    from rrarm.sim.sampled import SampledLoop
    from rrarm.sim.sampling import Sampling
    if not isinstance(control, Sampling):
        raise ValueError(f"control must be a rrarm.sim.sampling.Sampling, got {type(control).__name__}")
    if tau_max is not None:
        raise ValueError("tau_max: a sampled-data run limits the held torque by control.saturation; give it there")
    _, per_sample = grid.check_control(dt, output_dt, control.rate)
    return SampledLoop(plant, controller, reference, control, dt=dt, periods_per_sample=per_sample,
                       samples_per_chunk=samples_per_chunk, parametric=parametric).resolved()


class _Run:
    """The samples of one run: Z (N + 1, nz), row i the state z at sample i (written in place by
    the compiled loop), and S (N + 1, n_sig) the logged signals of each row.  They are the
    SimResult's memory (its arrays are views of them): a run holds its result and nothing else
    that grows with its samples (tests/scenarios/test_scenario_limits.py)."""

    def __init__(self, loop: ClosedLoop, fns, n_samples: int, w: np.ndarray):
        self.loop, self.w = loop, w
        self.Z = np.empty((n_samples + 1, loop.nz))
        self.Z[0] = loop.initial()
        self.S = np.empty((n_samples + 1, sum(size for _, size in loop.signal_layout)))
        self.single = buffered(fns.signal_vector)

    def check(self, i: int, k: int, output_dt: float, state_bound: float) -> None:
        """Rows i + 1 .. i + k are new: SimulationDiverged at the first that is not finite or not
        inside the bound."""
        X = self.Z[i + 1:i + 1 + k]
        # The common case first: min and max of the contiguous rows (the step counter and the
        # plant parameters inside the bound too), no temporary; NaN compares False.
        if not (X.max() <= state_bound and X.min() >= -state_bound):
            _check(X, (i + 1 + np.arange(k)) * output_dt, state_bound, self.loop.nx)

    def result(self, name: str, events: tuple) -> SimResult:
        """The SimResult over Z and S, once the last row's signals are in (the chunks log the
        states they start from)."""
        self.single(self.Z[-1], self.w, self.S[-1])
        return SimResult.from_states(self.loop, self.Z, self.S, name=name, events=events)


def _per_joint(tau_max, n: int) -> tuple:
    """A positive, finite torque limit for each of the plant's n joints (a scalar applies to all)."""
    return arguments.torque_limits(tau_max, n)


def check_options(samples_per_chunk, state_bound, progress, compiled, name, parametric=True) -> None:
    """simulate()'s and simulate_batch()'s options (rrarm.sim.arguments), each named when refused."""
    arguments.count("samples_per_chunk", samples_per_chunk)
    arguments.positive("state_bound", state_bound)
    for key, value in (("progress", progress), ("compiled", compiled), ("parametric", parametric)):
        arguments.flag(key, value)
    arguments.text("name", name)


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
        from rich.console import Console
        from rich.markup import escape
        from rich.progress import BarColumn, Progress, TimeRemainingColumn, TextColumn
        # The name comes from the scenario file: text, never markup.  On stderr, beside the other
        # messages (on stdout it would leave an empty line in a redirected summary).
        self.bar = Progress(TextColumn(f"[bold]{escape(self.name)}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                            TimeRemainingColumn(), transient=True, console=Console(stderr=True))
        self.bar.__enter__()
        task = self.bar.add_task(self.name, total=self.total)
        return lambda n: self.bar.advance(task, n)

    def __exit__(self, *exc):
        if self.show:
            self.bar.__exit__(*exc)
        return False
