"""Step responses of one joint (overshoot, settling time, peak error) and the switch times of a
pulse reference.  Definitions in step_response's docstring."""
from __future__ import annotations

import math

import numpy as np

from rrarm.analysis.samples import time_eps


# -- step responses ---------------------------------------------------------------------------------
def time_to_stay_within(t: np.ndarray, x: np.ndarray, band: float, t_start: float):
    """Time after t_start from which |x| <= band holds until the last sample of the window: 0 if it
    always holds, None if the last sample is outside.  The crossing is interpolated linearly in |x|
    between the last sample outside and the next one."""
    a = np.abs(x)
    out = a > band
    if not out.any():
        return 0.0
    if out[-1]:
        return None
    k = int(np.flatnonzero(out)[-1])
    frac = (a[k] - band) / (a[k] - a[k + 1])
    return float(t[k] + frac * (t[k + 1] - t[k]) - t_start)


def step_response(t, y, y_d, e, t_switch: float, t_end: float = math.inf, tol: float = 0.02,
                  min_step: float = 1e-6, eps: float | None = None) -> dict:
    """Response of one joint to a change of its desired value at t_switch, over the window
    W = {t_k : t_switch <= t_k < t_end} (the whole remainder when t_end is inf).

    - before  y0 = y_d at the last sample before t_switch (y at the first sample if there is none)
    - final   yf = y_d at the last sample of W (the new steady value of the desired signal; with a
              reference model y_d itself is smooth, so the step is its change, not a jump)
    - step    D = yf - y0
    - overshoot (%)   OS = 100 max(0, max_W sign(D) (y - yf)) / |D|              (None if |D| < min_step)
    - settling time   Ts = (time after t_switch from which |y - yf| <= tol |D| for the rest of W)
    - peak error      max_W |e|, and the time of that peak after t_switch
    - peak time       time after t_switch of the largest excursion beyond yf (None without overshoot)
    eps: the time tolerance (samples.time_eps(t) unless given: callers over many switches pass it).
    """
    t, y, y_d, e = (np.asarray(a, float) for a in (t, y, y_d, e))
    eps = time_eps(t) if eps is None else eps
    # t is increasing: the window is one slice (bisection, not a mask over the whole run).
    i0, i1 = np.searchsorted(t, t_switch - eps, "left"), np.searchsorted(t, t_end - eps, "left")
    idx = np.arange(i0, i1)
    if idx.size == 0:
        raise ValueError(f"no samples in the window [{t_switch}, {t_end})")
    y0 = y_d[i0 - 1] if i0 > 0 else y[0]
    yf = y_d[idx[-1]]
    D = yf - y0
    tw, yw, ew = t[idx], y[idx], e[idx]
    k_e = int(np.argmax(np.abs(ew)))
    out = {"time": float(t_switch), "window_end": float(tw[-1]), "before": y0, "final": yf, "step": D,
           "peak_abs_e": float(np.abs(ew[k_e])), "peak_abs_e_time": float(tw[k_e] - t_switch),
           "overshoot_pct": None, "peak_time": None, "settling_time": None}
    if abs(D) >= min_step:
        excess = np.sign(D) * (yw - yf)
        k = int(np.argmax(excess))
        out["overshoot_pct"] = 100.0 * max(0.0, float(excess[k])) / abs(D)
        out["peak_time"] = float(tw[k] - t_switch) if excess[k] > 0 else None
        out["settling_time"] = time_to_stay_within(tw, yw - yf, tol * abs(D), t_switch)
    return out


def desired_steps_of(reference) -> tuple:
    """The times at which a reference's desired signal jumps (its ``desired_steps()``; a reference
    without one is continuous: a sinusoid, a circle, a set-point from t = 0, a pulse train through the
    reference model W_m)."""
    steps = getattr(reference, "desired_steps", None)
    return tuple(float(s) for s in steps()) if steps is not None else ()


def settled_start(start: float, end: float, settle_window: float, steps=(), eps: float = 0.0) -> float:
    """Where a "settled" window over [start, end] begins: settle_window seconds after the later of
    `start` and the last step of the desired signal in [start, end] -- never on a step, where the error
    is the step itself."""
    last = max((s for s in steps if start - eps <= s <= end + eps), default=start)
    return max(start, last) + settle_window


def switch_times_of(reference, t_final: float) -> dict[int, list[float]]:
    """{joint: [times at which its command switches]} for a PulseTrains reference, {} otherwise."""
    if hasattr(reference, "pulse_trains"):
        # one train per joint (r1, r2 of Fig. 4 for the paper's arm)
        return {j: [float(x) for x in pulse.switch_times(t_final)] for j, (_, pulse) in enumerate(reference.pulse_trains())}
    return {}
