"""The time windows the figures zoom into, chosen from the run itself so that they always lie inside
it and show something:

- a long periodic run (more than LONG_RUN_PERIODS periods of its reference: 400 s of the paper's
  4-5 s sinusoids are 80-100 of them, which a whole-run panel draws as one solid band) is shown
  also over its first and its last ZOOM_PERIODS periods: the transient and the converged motion;
- a comparison of controllers (paper Figs. 12-14) zooms into the switches it compares: from 5 %
  of a pulse period before r1's compared switch to 20 % of a period after r2's (the paper's
  195-230 s for switches at 200 and 210 s of 100 s trains; a run too short for them, its last
  switch); without pulses, around the first
  payload event (from 5 % of the run before it to 25 % after); otherwise the last fifth of the run.
"""
from __future__ import annotations

LONG_RUN_PERIODS = 20
ZOOM_PERIODS = 3


def period_of(result, longest: bool = True) -> float | None:
    """The longest (or shortest) time scale of the run's reference -- a sinusoid's, circle's or
    pulse train's period; rrarm.sim.limits reads the same time_scales -- or None without one.  A
    force profile's segments (a sine between two times) do not repeat over the run: not periods."""
    reference = (getattr(result, "meta", None) or {}).get("reference")
    scales = reference.time_scales() if hasattr(reference, "time_scales") else ()
    periods = [float(seconds) for field, seconds, _ in scales if seconds > 0 and not field.startswith("segments")]
    return (max(periods) if longest else min(periods)) if periods else None


def _clip(lo: float, hi: float, t0: float, t1: float) -> tuple[float, float]:
    lo, hi = max(lo, t0), min(hi, t1)
    return (lo, hi) if hi > lo else (t0, t1)


def periodic_windows(result) -> list[tuple[float, float]]:
    """[(start window), (end window)] of a long periodic run, [] for any other run."""
    t0, t1 = float(result.t[0]), float(result.t[-1])
    period = period_of(result)
    if period is None or t1 - t0 <= LONG_RUN_PERIODS * period:
        return []
    span = ZOOM_PERIODS * period
    return [(t0, t0 + span), (t1 - span, t1)]


def comparison_window(results: dict) -> tuple[float, float]:
    """The zoom window of the comparison figure (module docstring), inside the first run."""
    from rrarm.analysis.report import comparison_switches
    from rrarm.analysis.steps import switch_times_of
    first = next(iter(results.values()))
    t0, t1 = float(first.t[0]), float(first.t[-1])
    reference = (first.meta or {}).get("reference")
    trains = dict(reference.pulse_trains()) if hasattr(reference, "pulse_trains") else {}
    if trains:
        switches = switch_times_of(reference, t1)
        s1, s2 = comparison_switches(switches, t1)
        period = max(p.period for p in trains.values())
        if s1 is None or not t0 <= s1 < t1:       # a short run: its last switch instead
            inside = sorted(s for times in switches.values() for s in times if t0 <= s < t1)
            s1 = s2 = inside[-1] if inside else None
        if s1 is not None:
            end = s2 if s2 is not None and s1 <= s2 < t1 else s1
            return _clip(s1 - 0.05 * period, end + 0.2 * period, t0, t1)
    events = sorted(float(ev.time) for ev in first.events if t0 < ev.time < t1)
    if events:
        span = t1 - t0
        return _clip(events[0] - 0.05 * span, events[0] + 0.25 * span, t0, t1)
    return (t1 - 0.2 * (t1 - t0), t1)


def inside(window, result) -> tuple[float, float]:
    """A requested window cut to the run (the whole run when they do not overlap)."""
    return _clip(float(window[0]), float(window[1]), float(result.t[0]), float(result.t[-1]))


def label(window: tuple[float, float]) -> str:
    lo, hi = window
    return f"{lo:.4g}-{hi:.4g} s"
