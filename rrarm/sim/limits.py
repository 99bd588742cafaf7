"""What one scenario file, or one simulate() call, may ask of the machine -- checked before
anything is allocated or run, so that a typo (``t_final: 1.0e9``, ``dt: 1.0e-12``, a pulse period
of 1e-8 s) is refused in one line instead of a MemoryError after an 18 TiB allocation, a
std::bad_alloc, or minutes of work.  Within these limits nothing changes.

Every limit is a module constant, documented here:

- MAX_MEMORY_MB: what the stored samples of a run may take.  A run stores one row per sample
  (t_final / output_dt + 1 rows) of ``stored_columns`` float64 columns: nz = the closed loop's
  states + step counter + plant parameters (SimResult's t, q, qd, xc, p) and the logged signals
  (tau, the desired signals, task-space and force signals).  A `compare` scenario keeps every
  controller's result, so their sizes add up.  simulate() itself allocates nothing else that grows
  with the number of samples (one chunk of states and signals at a time).  Raise it with
  ``load_scenario(path, max_memory_mb=...)`` / ``simulate(..., max_memory_mb=...)`` (the CLI's
  --max-memory MB).
  A scenario (rrarm-sim, load_scenario) is checked on stored samples x RUN_MEMORY_FACTOR, the
  measured peak of a whole run with its outputs; simulate() on the stored samples themselves.
- MAX_RK4_STEPS: total RK4 steps of a scenario, t_final / dt per controller, summed.
- MAX_CONTROLLERS, MAX_EVENTS, MAX_FORCE_SEGMENTS: what a scenario may list.
- MIN_STEPS_PER_PERIOD: RK4 steps of dt per period of a reference (sinusoid 2 pi / omega, pulse
  period, width and low time, circle period, force sine period).
- MAX_PULSE_SWITCHES: switches of one pulse train over the horizon.
- the YAML shape of a scenario file: MAX_FILE_BYTES, MAX_DEPTH, MAX_ENTRIES, MAX_NODES (defined by
  rrfiles.yaml12, which reads scenarios and robot descriptions alike).
"""
from __future__ import annotations

import math
import numbers

from rrfiles.yaml12 import MAX_DEPTH, MAX_ENTRIES, MAX_FILE_BYTES, MAX_NODES  # noqa: F401 -- the limits, listed here

# 2 GiB: a paper run (400 s at 100 Hz, ~45 columns) stores 14 MB, so this leaves two orders of
# magnitude for long horizons while staying below the RAM of a small machine or CI runner.
MAX_MEMORY_MB = 2048.0
# 2e8 steps: the compiled loop takes 0.5-2 us per RK4 step (bench/RESULTS.md; PD to opspace), so
# a run at the limit takes 2-7 minutes.  400 s at dt = 1e-3 is 4e5: 500 paper runs' worth.
MAX_RK4_STEPS = 200_000_000
# Classical RK4 on a sinusoid of 20 steps per period has a per-step phase error of order
# (2 pi / 20)^5 / 120 ~ 3e-5; fewer steps and the reference (or a pulse edge, which moves by
# up to one step) is not resolved -- and a period far below dt is a typo that only costs time.
MIN_STEPS_PER_PERIOD = 20
# Each switch of a pulse train is listed (Pulse.switch_times) and gets its own step-response
# metrics; the paper's runs have 8 per train.
MAX_PULSE_SWITCHES = 10_000
# What a scenario may list: each compare controller, payload event and force segment adds to the
# expression graph that is compiled (2000 force steps took gcc 130 s and 1 GB) or to the runs.
# The paper compares 3 controllers, grasps 1 payload and uses a handful of force segments.
MAX_CONTROLLERS = 20
MAX_EVENTS = 100
MAX_FORCE_SEGMENTS = 100
# A whole rrarm-sim run peaks at several times the stored samples: the result's arrays, the
# metrics' intermediates, the CSV text and the figures' copies (measured: 453 MB of stored samples
# peaked at 3.15 GB RSS with figures, 7x).  A scenario's budget is checked on stored samples x this.
RUN_MEMORY_FACTOR = 8


BYTES_PER_VALUE = 8             # float64


class LimitExceeded(ValueError):
    """A run that would exceed one of the limits above; ``field`` names what to change."""

    def __init__(self, field: str, reason: str):
        super().__init__(f"{field}: {reason}")
        self.field, self.reason = field, reason


def stored_columns(plant, controller, reference) -> int:
    """float64 values stored per sample by simulate() (ClosedLoop.stored_columns; milliseconds)."""
    from rrarm.sim.closed_loop import ClosedLoop
    plant = getattr(plant, "model_plant", plant)    # a MuJoCo plant's results are laid out as rrarm's plant's
    return ClosedLoop(plant, controller, reference).stored_columns


def megabytes(rows: int, columns: int) -> float:
    return rows * columns * BYTES_PER_VALUE / 2**20


def check_memory(rows: int, columns: int, max_memory_mb: float, field: str, hint: str,
                 what: str = "", factor: int = 1) -> None:
    """Refuse `rows` x `columns` float64 values (times `factor` for what a run keeps beside them)
    over the budget (what: ' for 3 controllers')."""
    need = megabytes(rows, columns) * factor
    if need > max_memory_mb:
        n, mb = (f"{rows}" if rows < 10**6 else f"{rows:.3g}"), (f"{need:.0f}" if need >= 100 else f"{need:.3g}")
        with_outputs = (f" with the run's outputs (x {factor}, rrarm.sim.limits.RUN_MEMORY_FACTOR)"
                        if factor != 1 else "")
        raise LimitExceeded(field, f"storing {n} samples x {columns} values{what} needs {mb} MB{with_outputs}, "
                                   f"over the memory budget of {max_memory_mb:g} MB; use a larger output_dt "
                                   f"or a shorter t_final, or {hint}")


def check_steps(t_final: float, dt: float, runs: int = 1, t_final_field: str = "t_final",
                dt_field: str = "dt") -> None:
    """Refuse more than MAX_RK4_STEPS steps in all.  Names t_final when the horizon alone is too
    long (at the default dt = 1e-3 too), dt otherwise."""
    steps = t_final / dt * runs
    if steps > MAX_RK4_STEPS:
        field = t_final_field if t_final / 1e-3 * runs > MAX_RK4_STEPS else dt_field
        what = f" x {runs} controllers" if runs > 1 else ""
        raise LimitExceeded(field, f"t_final / dt = {t_final:g} / {dt:g}{what} is {steps:.3g} RK4 steps, over the "
                                   f"limit of {MAX_RK4_STEPS:.3g} (rrarm.sim.limits.MAX_RK4_STEPS); use a larger dt "
                                   f"or a shorter t_final")


def check_reference(reference, dt: float, t_final: float, prefix: str = "reference") -> None:
    """Refuse a reference time scale shorter than MIN_STEPS_PER_PERIOD steps of dt, and a pulse
    train that switches more than MAX_PULSE_SWITCHES times before t_final."""
    scales = reference.time_scales() if hasattr(reference, "time_scales") else ()
    for field, seconds, what in scales:
        if not seconds >= MIN_STEPS_PER_PERIOD * dt:
            raise LimitExceeded(f"{prefix}.{field}", f"{what} {seconds:.3g} s is {seconds / dt:.3g} RK4 steps of "
                                f"dt = {dt:g} s, fewer than {MIN_STEPS_PER_PERIOD} "
                                f"(rrarm.sim.limits.MIN_STEPS_PER_PERIOD): make it longer or dt smaller")
    for field, pulse in getattr(reference, "pulse_trains", lambda: ())():
        n = pulse.switch_count(t_final)
        if n > MAX_PULSE_SWITCHES:
            raise LimitExceeded(f"{prefix}.{field}.period", f"the pulse train switches {n:.3g} times before t_final "
                                f"= {t_final:g} s, over the limit of {MAX_PULSE_SWITCHES} "
                                f"(rrarm.sim.limits.MAX_PULSE_SWITCHES); use a longer period")


# -- a whole scenario, fields named as in its file ---------------------------------------------------
def check_scenario(scenario) -> None:
    """The step count, the counts of controllers, events and force segments, and the reference's
    time scales (cheap: nothing is built but the reference)."""
    sim = scenario.simulation
    counts = (("compare", len(scenario.controllers_spec()), MAX_CONTROLLERS, "controllers", "MAX_CONTROLLERS"),
              ("events", len(scenario.events), MAX_EVENTS, "events", "MAX_EVENTS"),
              ("reference.segments", len(getattr(scenario.reference, "segments", ()) or ()), MAX_FORCE_SEGMENTS,
               "segments", "MAX_FORCE_SEGMENTS"))
    for field, n, limit, what, name in counts:
        if n > limit:
            raise LimitExceeded(field, f"{n} {what}, over the limit of {limit} (rrarm.sim.limits.{name})")
    check_steps(sim.t_final, sim.dt, runs=len(scenario.controllers_spec()), t_final_field="simulation.t_final",
                dt_field="simulation.dt")
    check_reference(scenario.reference.build(), sim.dt, sim.t_final)


def check_scenario_memory(scenario, max_memory_mb: float) -> None:
    """The stored samples of every controller's run (run_scenario keeps them all), times
    RUN_MEMORY_FACTOR for what the run's outputs take beside them."""
    sim = scenario.simulation
    plant, reference = scenario.build_plant(), scenario.reference.build()
    controllers = scenario.build_controllers()
    columns = sum(stored_columns(plant, c, reference) for c in controllers.values())
    what = f" ({len(controllers)} controllers)" if len(controllers) > 1 else ""
    check_memory(round(sim.t_final / sim.output_dt) + 1, columns, max_memory_mb, "simulation.t_final",
                 "raise the limit with --max-memory MB", what, factor=RUN_MEMORY_FACTOR)


def positive_megabytes(value, name: str = "max_memory_mb") -> float:
    """The memory budget argument: a positive finite number of MB (not a bool or a string)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: must be a positive number of megabytes, got {value!r}")
    return float(value)
