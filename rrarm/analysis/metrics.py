"""Performance numbers of a run (the contents of metrics.json) and the comparison of paper VII.C.

Everything returned is plain JSON: floats, ints, strings, lists, dicts and ``None`` (a number that
is undefined, e.g. the overshoot of a joint whose desired value did not change, or a settling
time that is not reached inside its window).  Joints are indexed from 0 in arguments
(``joint=0``, ``switch_times={0: [...]}``) and listed in joint order in the output.

Notation: samples t_0 < ... < t_{N-1}, T = t_{N-1} - t_0, e = q - q_d, edot = qd - qd_d.
Integrals are trapezoid sums over the stored samples.
"""
from __future__ import annotations

import bisect
import math

import numpy as np

# The public names of the metrics family stay importable from here (tests, plots, report and
# users' scripts import them from rrarm.analysis.metrics); each lives in its own module.
from rrarm.analysis.comparison import compare, paper_claims  # noqa: F401
from rrarm.analysis.parameters import (  # noqa: F401
    FRICTION_NAMES, THETA_HAT, _parameters_at, arm_of, base_error_history, base_labels, base_matrix, base_names,
    base_of, theta_hat_of, theta_names, true_theta)
from rrarm.analysis.run_robot import axes_of
from rrarm.analysis.samples import integral, plain_json, time_eps
from rrarm.analysis.steps import (  # noqa: F401
    desired_steps_of, settled_start, step_response, switch_times_of, time_to_stay_within)
from rrarm.analysis.tables import comparison_rows, format_table, rich_table  # noqa: F401


# -- the metrics of one run -------------------------------------------------------------------------
def _joints(t: np.ndarray, e: np.ndarray, edot: np.ndarray, tau: np.ndarray, settled_from: float) -> list[dict]:
    T = float(t[-1] - t[0])

    def rms(y):
        return np.sqrt(integral(t, y**2) / T) if T > 0 else np.abs(y[0])
    late = t >= settled_from - time_eps(t)
    iae, ise = integral(t, np.abs(e)), integral(t, e**2)
    e_rms, edot_rms, tau_rms = rms(e), rms(edot), rms(tau)
    settled = np.abs(e[late]).max(axis=0) if late.any() else [None] * e.shape[1]
    return [{"iae": iae[i], "ise": ise[i], "rms_e": e_rms[i], "max_abs_e": np.abs(e[:, i]).max(),
             "max_abs_e_settled": settled[i], "rms_edot": edot_rms[i],
             "max_abs_tau": np.abs(tau[:, i]).max(), "rms_tau": tau_rms[i]} for i in range(e.shape[1])]


def _tracking(t, e, edot, tau, settled_from: float) -> dict:
    joints = _joints(t, e, edot, tau, settled_from)
    settled = [j["max_abs_e_settled"] for j in joints if j["max_abs_e_settled"] is not None]
    return {"joints": joints, "max_abs_e_settled": max(settled) if settled else None}


def metrics(result, settle_window: float | None = None, switch_times: dict | None = None,
            tol: float = 0.02, min_step: float = 1e-6, desired_steps=None) -> dict:
    """The performance numbers of a run, as plain JSON.

    ``settled_from``: where every "settled" number (joint, task space, force) starts: settle_window
    seconds (default 10 % of the horizon, 0.1 T) after the later of t_0 and the last step of the
    desired signal (desired_steps: the times at which it jumps, by default the run's reference's,
    rrarm.analysis.steps.desired_steps_of; a force profile's steps).  So a settled number never starts
    on a step, where the error is the step itself; None when that start is after the last sample.

    ``joints`` (one dict per joint i; not a plant's padding axis, rrarm.analysis.run_robot.axes_of):
        iae = int |e_i| dt,  ise = int e_i^2 dt,  rms_e = sqrt(ise / T),
        max_abs_e = max_k |e_i(t_k)|,
        max_abs_e_settled = max |e_i(t_k)| over t_k >= settled_from,
        rms_edot = sqrt(int edot_i^2 dt / T),  max_abs_tau = max |tau_i|,  rms_tau = sqrt(int tau_i^2 dt / T).
    ``max_abs_e_settled``: the largest of the joints' max_abs_e_settled.

    ``steps`` (one entry per joint i and switch time t_s in switch_times[i] with t_0 <= t_s < t_{N-1};
    switch_times maps a joint index to the times its command switches, see switch_times_of): the
    response of q_i over the window from t_s to the next switch time of any joint (or the end), see
    step_response for the definitions of before, final, step D, overshoot_pct
    (100 max(0, max sign(D)(q_i - final)) / |D|), settling_time (|q_i - final| <= tol |D| from
    then on; tol = 2 %), peak_abs_e (max |e_i| in the window).

    ``theta`` and ``base_parameters`` (when the controller has states theta_hat1..theta_hat9, or
    ..11 with friction), at the last sample: names; estimate (theta_hat, and its base combinations
    B theta_hat, see base_matrix); true (eq. 22 of the plant's parameters result.p[-1], arm plants
    only, else None) and then error = estimate - true, abs_error = |error|, rel_error =
    |error| / |true| per entry (None where true = 0), error_norm = ||error||_2 and
    relative_error = ||error||_2 / ||true||_2; base_parameters.relative_error_initial is the latter
    at the first sample.  Only the base parameters are identifiable: theta's own error need not shrink.

    ``segments`` (when the run has parameter events at T_1 < ... < T_m, with T_0 = t_0 and
    T_{m+1} = t_{N-1}): one per interval [T_k, T_{k+1}], with its joints / max_abs_e_settled
    (integrals over the closed interval, so the segments' iae and ise add up to the run's;
    settled_from: settle_window after the later of T_k and the desired signal's last step in the
    interval) and, for adaptive controllers, the parameter errors against
    the truth of that segment at its first sample (``parameters_start``, the sample at T_k, which
    already has the new parameters) and at its last sample before T_{k+1} (``parameters_end``),
    each as {'theta': ..., 'base_parameters': ...}.
    """
    # The joints a plant has (not the mass-spring's padding axis: rrarm.analysis.run_robot.axes_of).
    shown = axes_of(result)
    # result.e is computed on each access (q - q_d, N x n): once here, not once per step below.
    e_all = result.e
    t, e, edot, tau = result.t, e_all[:, shown], result.edot[:, shown], result.tau[:, shown]
    t0, t1 = float(t[0]), float(t[-1])
    if settle_window is None:
        settle_window = 0.1 * (t1 - t0)
    if settle_window < 0:
        raise ValueError(f"settle_window must be non-negative, got {settle_window}")
    jumps = desired_steps_of(result.meta.get("reference")) if desired_steps is None else tuple(desired_steps)
    eps = time_eps(t)
    settled_from = settled_start(t0, t1, settle_window, jumps, eps)
    out = {"name": result.name, "controller": result.meta.get("controller"), "plant": result.meta.get("plant"),
           "horizon": [t0, t1], "samples": len(t), "settle_window": float(settle_window),
           "settled_from": settled_from if settled_from <= t1 + eps else None,
           **_tracking(t, e, edot, tau, settled_from)}

    steps = []
    # Linear in the number of switches: eps once, the next switch by bisection (a pulse train may
    # switch thousands of times; rescanning the list and np.diff(t) per switch was quadratic).
    all_switches = sorted({float(s) for times in (switch_times or {}).values() for s in times})
    for j, times in sorted((switch_times or {}).items()):
        j = int(j)
        if not 0 <= j < result.q.shape[1]:
            raise ValueError(f"switch_times names joint {j}; joints are 0..{result.q.shape[1] - 1}")
        for ts in sorted(float(s) for s in times):
            if not t0 - eps <= ts < t1 - eps:
                continue
            k = bisect.bisect_right(all_switches, ts + eps)
            t_next = all_switches[k] if k < len(all_switches) else math.inf
            steps.append({"joint": j, **step_response(t, result.q[:, j], result.desired["q_d"][:, j], e_all[:, j],
                                                      ts, t_next, tol=tol, min_step=min_step, eps=eps)})
    out["steps"] = sorted(steps, key=lambda s: (s["time"], s["joint"]))

    hat = theta_hat_of(result)
    true = None if hat is None else true_theta(result, hat.shape[1])
    if hat is not None:
        out.update(_parameters_at(hat, true, -1, *arm_of(result)))
        if true is not None:
            out["base_parameters"]["relative_error_initial"] = \
                _parameters_at(hat, true, 0, *arm_of(result))["base_parameters"]["relative_error"]

    if result.events:
        order = sorted(result.events, key=lambda ev: ev.time)
        bounds = [t0, *(float(ev.time) for ev in order), t1]
        labels = ["start", *(ev.label for ev in order)]
        segments = []
        for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
            last = k == len(bounds) - 2
            closed = np.flatnonzero((t >= a - eps) & (t <= b + eps))
            own = np.flatnonzero((t >= a - eps) & ((t <= b + eps) if last else (t < b - eps)))
            if own.size == 0:
                continue
            seg_from = settled_start(a, b, settle_window, jumps, eps)
            seg = {"start": a, "end": b, "label": labels[k], "settled_from": seg_from if seg_from <= b + eps else None,
                   **_tracking(t[closed], e[closed], edot[closed], tau[closed], seg_from)}
            if hat is not None:
                seg["parameters_start"] = _parameters_at(hat, true, int(own[0]), *arm_of(result))
                seg["parameters_end"] = _parameters_at(hat, true, int(own[-1]), *arm_of(result))
            segments.append(seg)
        out["segments"] = segments
    # Task-space, force and singularity numbers of operational-space / force runs (rrarm.analysis.task_metrics).
    from rrarm.analysis.task_metrics import task_metrics
    out.update(task_metrics(result, settled_from))
    return plain_json(out)
