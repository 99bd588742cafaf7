"""The time grid of a run, validated in one place for the scenario schema (simulation.*), the
CLI's --t-final and simulate(): RK4 steps of dt, one stored sample every output_dt (a whole number
of steps), t_final a whole number of samples; event times on the sample grid, inside [0, t_final).

    steps_per_sample, n_samples = check_grid(t_final, dt, output_dt)
"""
from __future__ import annotations

import math
import numbers

REL_TOL = 1e-9          # a ratio within 1e-9 of an integer is that integer (0.3 / 0.01 = 29.999999999999996)
EVENT_ABS_TOL = 1e-9    # [s] an event time within 1 ns of a sample is at that sample


class GridError(ValueError):
    """A time grid that cannot be run; ``field`` names what to change (t_final, dt, output_dt)."""

    def __init__(self, field: str, reason: str):
        super().__init__(reason)
        self.field, self.reason = field, reason


def check_grid(t_final, dt, output_dt) -> tuple[int, int]:
    """(steps per sample, number of samples) of a grid, or GridError naming the field."""
    values = {"t_final": t_final, "dt": dt, "output_dt": output_dt}
    for key, v in values.items():
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise GridError(key, f"t_final, dt and output_dt must be finite numbers; got {t_final}, {dt}, {output_dt}")
    for key, v in values.items():
        if not v > 0:
            raise GridError(key, f"{key} must be positive, got {v}")
    if not all(math.isfinite(r) for r in (t_final / dt, output_dt / dt, t_final / output_dt)):
        # e.g. t_final 1e308, dt 1e-300: the step counts would overflow.
        raise GridError("t_final", f"t_final / dt = {t_final:g} / {dt:g} is not a finite number of RK4 steps")
    if output_dt < dt:
        raise GridError("output_dt", f"output_dt ({output_dt}) must be >= dt ({dt})")
    k = round(output_dt / dt)
    if not math.isclose(k * dt, output_dt, rel_tol=REL_TOL):
        raise GridError("output_dt", f"output_dt ({output_dt}) must be a multiple of dt ({dt})")
    if t_final < output_dt:
        raise GridError("t_final", f"t_final ({t_final}) is shorter than output_dt ({output_dt})")
    n = round(t_final / output_dt)
    if not math.isclose(n * output_dt, t_final, rel_tol=REL_TOL):
        raise GridError("t_final", f"t_final ({t_final}) must be a multiple of output_dt ({output_dt})")
    return int(k), int(n)


def check_horizon(t_final, output_dt) -> int:
    """A new horizon for a grid of sample spacing output_dt (the CLI's --t-final): its sample count,
    by check_grid's own rules (a grid of one step per sample)."""
    try:
        return check_grid(t_final, output_dt, output_dt)[1]
    except GridError:
        raise GridError("t_final", f"must be a positive multiple of output_dt ({output_dt}), got {t_final}") from None


def event_sample(time, output_dt, t_final) -> int:
    """The sample index of an event time: a multiple of output_dt before t_final, else GridError."""
    if not time < t_final:
        raise GridError("time", f"event at {time} s is not before t_final {t_final}")
    i = round(time / output_dt)
    if not math.isclose(i * output_dt, time, abs_tol=EVENT_ABS_TOL) or i < 0:
        raise GridError("time", f"event time {time} must be a multiple of output_dt {output_dt}")
    return i


def check_control(dt, output_dt, rate) -> tuple[int, int]:
    """(RK4 steps per control period, control periods per stored sample) of a sampled-data run at
    `rate` Hz (docs/sampled.md): the period 1/rate a whole number of steps dt, output_dt a whole
    number of periods; else GridError naming rate or output_dt."""
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real) or not math.isfinite(rate) or not rate > 0:
        raise GridError("rate", f"rate must be a positive number of Hz, got {rate}")
    period = 1.0 / rate
    m = round(period / dt)
    if m < 1 or not math.isclose(m * dt, period, rel_tol=REL_TOL):
        raise GridError("rate", f"the control period 1/rate = {period:.6g} s must be a whole multiple of "
                                f"dt = {dt:g} s (rate {rate:g} Hz)")
    k = round(output_dt / (m * dt))
    if k < 1 or not math.isclose(k * m * dt, output_dt, rel_tol=REL_TOL):
        raise GridError("output_dt", f"output_dt ({output_dt:g} s) must be a whole multiple of the control "
                                     f"period 1/rate = {period:.6g} s")
    return int(m), int(k)
