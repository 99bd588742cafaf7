"""Performance numbers of a run (the contents of metrics.json) and the comparison of paper VII.C.

Everything returned is plain JSON: floats, ints, strings, lists, dicts and ``None`` (a number that
is undefined, e.g. the overshoot of a joint whose desired value did not change, or a settling
time that is not reached inside its window).  Joints are indexed from 0 in arguments
(``joint=0``, ``switch_times={0: [...]}``) and listed in joint order in the output.

Notation: samples t_0 < ... < t_{N-1}, T = t_{N-1} - t_0, e = q - q_d, edot = qd - qd_d.
Integrals are trapezoid sums over the stored samples.
"""
from __future__ import annotations

import math
import re

import numpy as np

THETA_HAT = re.compile(r"theta_hat(\d+)$")
FRICTION_NAMES = ("d1", "d2")


# -- plain JSON values ------------------------------------------------------------------------------
def plain_json(x):
    """numpy scalars/arrays -> float/list; non-finite floats -> None (strict JSON has no NaN)."""
    if isinstance(x, dict):
        return {str(k): plain_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain_json(v) for v in x]
    if isinstance(x, np.ndarray):
        return [plain_json(v) for v in x.tolist()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    return x


def _integral(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Trapezoid integral over axis 0 (0 for a single sample)."""
    if len(t) < 2:
        return np.zeros(np.shape(y)[1:])
    return np.trapezoid(y, t, axis=0)


def _eps(t: np.ndarray) -> float:
    """Tolerance for comparing a time with the sample times (they are k * dt in floating point)."""
    return 1e-6 * float(np.min(np.diff(t))) if len(t) > 1 else 1e-9


# -- base parameters ----------------------------------------------------------------------------
def base_names() -> list[str]:
    """The base combinations as written in generated/rr/manifest.json, e.g. 'theta1 + theta2 + theta5'."""
    from rrarm.model.generated import manifest
    return list(manifest()["theta_b"])


def base_matrix() -> np.ndarray:
    """B : (5, 9), theta_b = B theta, read from the manifest's theta_b strings by
    rrarm.model.base_parameters (docs/design.md §2: theta1+theta2+theta5, theta3+theta6, theta4, theta7+theta8,
    theta9).  Then Y theta = Y_b B theta.  A copy: callers may modify it."""
    from rrarm.model.base_parameters import base_matrix as cached
    return np.array(cached(), float)


def base_of(theta) -> np.ndarray:
    """Base parameters of theta : (..., 9) -> (..., 5).  With the friction pair, (..., 11) -> (..., 7):
    the five combinations followed by d1, d2 (which are identifiable by themselves)."""
    theta = np.asarray(theta, float)
    B = base_matrix()
    n = B.shape[1]
    if theta.shape[-1] == n:
        return theta @ B.T
    if theta.shape[-1] == n + 2:
        return np.concatenate([theta[..., :n] @ B.T, theta[..., n:]], axis=-1)
    raise ValueError(f"theta must have {n} or {n + 2} entries in its last axis, got shape {theta.shape}")


# -- the adaptive parts of a result ------------------------------------------------------------------
def theta_hat_of(result) -> np.ndarray | None:
    """(N, 9) or (N, 11): the controller states named theta_hat1.. in index order; None if absent."""
    found = {}
    for j, name in enumerate(result.xc_names):
        m = THETA_HAT.match(name)
        if m and int(m.group(1)) not in found:
            found[int(m.group(1))] = j
    if not found:
        return None
    n = max(found)
    if sorted(found) != list(range(1, n + 1)):
        raise ValueError(f"theta_hat states are not contiguous: {sorted(found)}")
    return result.xc[:, [found[k] for k in range(1, n + 1)]]


def _is_arm(result) -> bool:
    from rrarm.model.arm import ArmParameters
    return result.p.ndim == 2 and result.p.shape[1] == len(ArmParameters.names())


def true_theta(result, n: int = 9) -> np.ndarray | None:
    """(N, n) eq. 22 (n = 9), or with d1, d2 appended (n = 11), of the plant's true parameters at
    each sample; None when the plant is not the arm."""
    if not _is_arm(result):
        return None
    from rrarm.model.arm import ArmParameters, RRArm
    rows, inverse = np.unique(result.p, axis=0, return_inverse=True)
    per_row = []
    for row in rows:
        arm = RRArm(ArmParameters(*row))
        per_row.append(arm.theta_friction if n == 11 else arm.theta)
    return np.asarray(per_row)[np.ravel(inverse)]


def theta_names(n: int = 9) -> list[str]:
    return [f"theta{i + 1}" for i in range(9)] + (list(FRICTION_NAMES) if n == 11 else [])


def base_labels(n: int = 9) -> list[str]:
    return base_names() + (list(FRICTION_NAMES) if n == 11 else [])


def base_error_history(result) -> np.ndarray | None:
    """(N,) ||base_of(theta_hat(t)) - theta_b(t)|| / ||theta_b(t)||, or None (no theta_hat / not the arm)."""
    hat = theta_hat_of(result)
    true = None if hat is None else true_theta(result, hat.shape[1])
    if true is None:
        return None
    bh, bt = base_of(hat), base_of(true)
    return np.linalg.norm(bh - bt, axis=1) / np.linalg.norm(bt, axis=1)


def _estimate(hat: np.ndarray, true: np.ndarray | None, names: list[str]) -> dict:
    """Estimate vs truth: error = hat - true, abs_error = |error|, rel_error = |error| / |true|
    (None where true = 0), error_norm = ||error||_2, relative_error = ||error||_2 / ||true||_2."""
    out = {"names": names, "estimate": hat, "true": true}
    if true is None:
        return out
    err = hat - true
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(true != 0, np.abs(err) / np.abs(true), np.nan)
    norm_true = np.linalg.norm(true)
    out.update({"error": err, "abs_error": np.abs(err), "rel_error": rel, "error_norm": np.linalg.norm(err),
                "relative_error": np.linalg.norm(err) / norm_true if norm_true > 0 else np.nan})
    return out


def _parameters_at(hat: np.ndarray, true: np.ndarray | None, i: int) -> dict:
    """{'theta': ..., 'base_parameters': ...} at sample i (see _estimate)."""
    n = hat.shape[1]
    return {"theta": _estimate(hat[i], None if true is None else true[i], theta_names(n)),
            "base_parameters": _estimate(base_of(hat[i]), None if true is None else base_of(true[i]),
                                         base_labels(n))}


# -- step responses ---------------------------------------------------------------------------------
def _time_to_stay_within(t: np.ndarray, x: np.ndarray, band: float, t_start: float):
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
                  min_step: float = 1e-6) -> dict:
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
    """
    t, y, y_d, e = (np.asarray(a, float) for a in (t, y, y_d, e))
    eps = _eps(t)
    in_w = (t >= t_switch - eps) & (t < t_end - eps)
    idx = np.flatnonzero(in_w)
    if idx.size == 0:
        raise ValueError(f"no samples in the window [{t_switch}, {t_end})")
    before = np.flatnonzero(t < t_switch - eps)
    y0 = y_d[before[-1]] if before.size else y[0]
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
        out["settling_time"] = _time_to_stay_within(tw, yw - yf, tol * abs(D), t_switch)
    return out


def switch_times_of(reference, t_final: float) -> dict[int, list[float]]:
    """{joint: [times at which its command switches]} for a PulseTrains reference, {} otherwise."""
    from rrarm.sim.references import PulseTrains
    if isinstance(reference, PulseTrains):
        return {0: [float(x) for x in reference.r1.switch_times(t_final)],
                1: [float(x) for x in reference.r2.switch_times(t_final)]}
    return {}


# -- the metrics of one run -------------------------------------------------------------------------
def _joints(t: np.ndarray, e: np.ndarray, edot: np.ndarray, tau: np.ndarray, settle_from: float) -> list[dict]:
    T = float(t[-1] - t[0])

    def rms(y):
        return np.sqrt(_integral(t, y**2) / T) if T > 0 else np.abs(y[0])
    late = t >= settle_from - _eps(t)
    iae, ise = _integral(t, np.abs(e)), _integral(t, e**2)
    e_rms, edot_rms, tau_rms = rms(e), rms(edot), rms(tau)
    settled = np.abs(e[late]).max(axis=0) if late.any() else [None] * e.shape[1]
    return [{"iae": iae[i], "ise": ise[i], "rms_e": e_rms[i], "max_abs_e": np.abs(e[:, i]).max(),
             "max_abs_e_settled": settled[i], "rms_edot": edot_rms[i],
             "max_abs_tau": np.abs(tau[:, i]).max(), "rms_tau": tau_rms[i]} for i in range(e.shape[1])]


def _tracking(t, e, edot, tau, settle_from: float) -> dict:
    joints = _joints(t, e, edot, tau, settle_from)
    settled = [j["max_abs_e_settled"] for j in joints if j["max_abs_e_settled"] is not None]
    return {"joints": joints, "max_abs_e_settled": max(settled) if settled else None}


def metrics(result, settle_window: float | None = None, switch_times: dict | None = None,
            tol: float = 0.02, min_step: float = 1e-6) -> dict:
    """The performance numbers of a run, as plain JSON.

    ``joints`` (one dict per joint i):
        iae = int |e_i| dt,  ise = int e_i^2 dt,  rms_e = sqrt(ise / T),
        max_abs_e = max_k |e_i(t_k)|,
        max_abs_e_settled = max |e_i(t_k)| over t_k >= t_0 + settle_window
            (settle_window in seconds; default 10 % of the horizon, 0.1 T),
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
    settle_window measured from T_k) and, for adaptive controllers, the parameter errors against
    the truth of that segment at its first sample (``parameters_start``, the sample at T_k, which
    already has the new parameters) and at its last sample before T_{k+1} (``parameters_end``),
    each as {'theta': ..., 'base_parameters': ...}.
    """
    t, e, edot, tau = result.t, result.e, result.edot, result.tau
    t0, t1 = float(t[0]), float(t[-1])
    if settle_window is None:
        settle_window = 0.1 * (t1 - t0)
    if settle_window < 0:
        raise ValueError(f"settle_window must be non-negative, got {settle_window}")
    out = {"name": result.name, "controller": result.meta.get("controller"), "plant": result.meta.get("plant"),
           "horizon": [t0, t1], "samples": len(t), "settle_window": float(settle_window),
           **_tracking(t, e, edot, tau, t0 + settle_window)}

    steps = []
    all_switches = sorted({float(s) for times in (switch_times or {}).values() for s in times})
    for j, times in sorted((switch_times or {}).items()):
        j = int(j)
        if not 0 <= j < result.q.shape[1]:
            raise ValueError(f"switch_times names joint {j}; joints are 0..{result.q.shape[1] - 1}")
        for ts in sorted(float(s) for s in times):
            if not t0 - _eps(t) <= ts < t1 - _eps(t):
                continue
            t_next = min([s for s in all_switches if s > ts + _eps(t)], default=math.inf)
            steps.append({"joint": j, **step_response(t, result.q[:, j], result.desired["q_d"][:, j], e[:, j],
                                                      ts, t_next, tol=tol, min_step=min_step)})
    out["steps"] = sorted(steps, key=lambda s: (s["time"], s["joint"]))

    hat = theta_hat_of(result)
    true = None if hat is None else true_theta(result, hat.shape[1])
    if hat is not None:
        out.update(_parameters_at(hat, true, -1))
        if true is not None:
            out["base_parameters"]["relative_error_initial"] = \
                _parameters_at(hat, true, 0)["base_parameters"]["relative_error"]

    if result.events:
        order = sorted(result.events, key=lambda ev: ev.time)
        bounds = [t0, *(float(ev.time) for ev in order), t1]
        labels = ["start", *(ev.label for ev in order)]
        segments = []
        eps = _eps(t)
        for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
            last = k == len(bounds) - 2
            closed = np.flatnonzero((t >= a - eps) & (t <= b + eps))
            own = np.flatnonzero((t >= a - eps) & ((t <= b + eps) if last else (t < b - eps)))
            if own.size == 0:
                continue
            seg = {"start": a, "end": b, "label": labels[k],
                   **_tracking(t[closed], e[closed], edot[closed], tau[closed], a + settle_window)}
            if hat is not None:
                seg["parameters_start"] = _parameters_at(hat, true, int(own[0]))
                seg["parameters_end"] = _parameters_at(hat, true, int(own[-1]))
            segments.append(seg)
        out["segments"] = segments
    # Task-space, force and singularity numbers of operational-space / force runs (rrarm.analysis.task_metrics).
    from rrarm.analysis.task_metrics import task_metrics
    out.update(task_metrics(result, settle_window))
    return plain_json(out)


# -- paper VII.C: PID vs MRAC vs hybrid --------------------------------------------------------------
def compare(results: dict, joint: int = 0, switches=(200.0, 210.0), window: float | None = None,
            tol: float = 0.02, e_tol: float | None = None, min_step: float = 1e-6) -> dict:
    """The comparison of paper VII.C (Figs. 12-14) for several runs with the same reference.

    For joint j = ``joint`` and each switch time s_k of ``switches`` the window is [s_k, s_{k+1});
    after the last switch it lasts ``window`` seconds (default: the gap between the last two
    switches, or to the end with a single switch), clipped to the run's end.  Per run and switch
    (step_response gives the definitions):

    - step: D_k = change of q_d_j across the switch (0 when j's command does not switch there);
    - peak_abs_e: max |e_j| in the window;
    - settling_time: of q_j, band tol |D_k| (2 %); None when D_k ~ 0 or not settled in the window;
    - convergence_time: time after s_k from which |e_j| <= e_tol for the rest of the window;
      e_tol defaults to tol |D_1| (2 % of the first step), the same for every run; 0 when |e_j|
      never leaves the band;
    - decay_time: time after s_k from which |e_j| <= tol max_window |e_j| (the error's own peak:
      a scale-free rate of decay, which says nothing about how large the error is);
    - overshoot_pct: when |D_k| >= min_step, 100 max(0, max sign(D_k)(q_j - final)) / |D_k|;
      otherwise (j's desired value does not move: on the arm, the switch reaches joint j only
      through coupling) the excursion 100 max |q_j - final| / |D_1|, relative to the first step,
      and overshoot_kind says 'disturbance' instead of 'step';
    - other_joints: {joint index: overshoot_pct} of the joints whose q_d steps at s_k.

    A switch outside a run's time span gives None for that run and switch (e.g. a scenario
    shortened for a test); compare does not raise for it.
    """
    switches = [float(s) for s in switches]
    if not switches or sorted(switches) != switches:
        raise ValueError(f"switches must be increasing and non-empty, got {switches}")
    out = {"joint": joint, "switches": switches, "tol": tol, "controllers": {}}
    for name, r in results.items():
        t, q, q_d, e = r.t, r.q, r.desired["q_d"], r.e
        if not 0 <= joint < q.shape[1]:
            raise ValueError(f"joint {joint} out of range")
        if window is not None:
            last_end = switches[-1] + window
        elif len(switches) > 1:
            last_end = switches[-1] + (switches[-1] - switches[-2])
        else:
            last_end = math.inf
        ends = [*switches[1:], last_end]
        per, D1 = {}, None
        for k, (s, end) in enumerate(zip(switches, ends)):
            if not t[0] - _eps(t) <= s < t[-1] - _eps(t):
                per[f"switch_{k + 1}"] = None           # the run does not reach this switch
                continue
            resp = step_response(t, q[:, joint], q_d[:, joint], e[:, joint], s, end, tol=tol, min_step=min_step)
            D1 = resp["step"] if D1 is None else D1
            tol_e = e_tol if e_tol is not None else tol * abs(D1)
            eps = _eps(t)
            sel = (t >= s - eps) & (t < end - eps)
            entry = {"time": s, "window_end": resp["window_end"], "step": resp["step"],
                     "peak_abs_e": resp["peak_abs_e"], "peak_abs_e_time": resp["peak_abs_e_time"],
                     "settling_time": resp["settling_time"], "e_tol": tol_e,
                     "convergence_time": _time_to_stay_within(t[sel], e[sel, joint], tol_e, s),
                     "decay_time": _time_to_stay_within(t[sel], e[sel, joint], tol * resp["peak_abs_e"], s)}
            if resp["overshoot_pct"] is not None:
                entry["overshoot_pct"], entry["overshoot_kind"] = resp["overshoot_pct"], "step"
            elif abs(D1) >= min_step:
                entry["overshoot_pct"] = 100.0 * float(np.abs(q[sel, joint] - resp["final"]).max()) / abs(D1)
                entry["overshoot_kind"] = "disturbance"
            else:
                entry["overshoot_pct"], entry["overshoot_kind"] = None, None
            others = {}
            for j in range(q.shape[1]):
                if j != joint:
                    rj = step_response(t, q[:, j], q_d[:, j], e[:, j], s, end, tol=tol, min_step=min_step)
                    if rj["overshoot_pct"] is not None:
                        others[j] = rj["overshoot_pct"]
            entry["other_joints"] = others
            per[f"switch_{k + 1}"] = entry
        out["controllers"][name] = per
    return plain_json(out)


def _resolve(names, pid, mrac, hybrid) -> tuple[str, str, str]:
    def kind(n: str):
        low = n.lower()
        if "hybrid" in low or "+" in low or ("pid" in low and ("mrac" in low or "adaptive" in low)):
            return "hybrid"
        if "pid" in low:
            return "pid"
        if "mrac" in low or "adaptive" in low:
            return "mrac"
        return None
    found = {}
    for n in names:
        found.setdefault(kind(n), []).append(n)
    chosen = []
    for role, given in (("pid", pid), ("mrac", mrac), ("hybrid", hybrid)):
        if given is not None:
            if given not in names:
                raise ValueError(f"{role}={given!r} is not one of the compared runs {list(names)}")
            chosen.append(given)
        elif len(found.get(role, [])) == 1:
            chosen.append(found[role][0])
        else:
            raise ValueError(f"cannot tell which run is the {role} one among {list(names)}: pass {role}=NAME")
    return tuple(chosen)


def _fmt(x) -> str:
    return "n/a" if x is None else f"{x:.4g}"


def paper_claims(cmp: dict, pid: str | None = None, mrac: str | None = None, hybrid: str | None = None,
                 no_overshoot_pct: float = 1.0) -> list[dict]:
    """Check the three statements of paper VII.C against a compare() result.  The runs are found by
    name ('pid', 'mrac' / 'adaptive', 'hybrid' or 'pid+mrac', case-insensitive) unless given.

    1. After the first switch (200 s) the hybrid's e_j converges fastest: its convergence_time is
       strictly the smallest (not converging in the window counts as infinite; a tie, e.g. two
       runs whose error never leaves the band, is not "fastest").  The evidence also lists the
       decay times and the settling times of q_j.
    2. At the first switch PID has the largest peak |e_j| and MRAC the smallest.
    3. At the second switch (210 s) PID shows no overshoot of q_j: overshoot_pct <= no_overshoot_pct
       (1 % by default; see compare() for what overshoot means when q_d_j does not step there).

    A claim whose switch some run does not reach is reported as not confirmed, and says so.
    """
    c = cmp["controllers"]
    p, m, h = _resolve(list(c), pid, mrac, hybrid)
    names = {"PID": p, "MRAC": m, "hybrid": h}
    switches = cmp["switches"]
    j = cmp["joint"] + 1
    s1 = switches[0]
    s2 = switches[1] if len(switches) > 1 else None

    def values(sw, key):
        entries = {k: c[n].get(sw) for k, n in names.items()}
        if any(v is None for v in entries.values()):
            return None
        return {k: v.get(key) for k, v in entries.items()}

    def listing(d, unit):
        return ", ".join(f"{k} {_fmt(v)}{unit}" for k, v in d.items())

    def missing(at):
        late = [k for k, n in names.items() if c[n].get(at) is None]
        return f"not tested: the {'/'.join(late)} run(s) end before the switch"

    claims = []
    conv = values("switch_1", "convergence_time")
    text1 = f"the hybrid (PID+MRAC) e_{j} converges fastest after the {s1:g} s switch"
    if conv is None:
        claims.append({"claim": text1, "confirmed": False, "evidence": missing("switch_1")})
    else:
        inf = math.inf
        key = {k: (v if v is not None else inf) for k, v in conv.items()}
        ok = key["hybrid"] < min(v for k, v in key.items() if k != "hybrid")
        e_tol = c[h]["switch_1"]["e_tol"]
        claims.append({"claim": text1, "confirmed": bool(ok), "evidence":
                       f"time for |e_{j}| to stay within {_fmt(e_tol)} rad after {s1:g} s: {listing(conv, ' s')}"
                       f"; decay to 2 % of its own peak: {listing(values('switch_1', 'decay_time'), ' s')}"
                       f"; 2 % settling time of q_{j}: {listing(values('switch_1', 'settling_time'), ' s')}"})

    peak = values("switch_1", "peak_abs_e")
    text2 = f"at the {s1:g} s switch PID has the largest |e_{j}| and MRAC the smallest"
    if peak is None:
        claims.append({"claim": text2, "confirmed": False, "evidence": missing("switch_1")})
    else:
        ok = peak["PID"] > max(peak["MRAC"], peak["hybrid"]) and peak["MRAC"] < min(peak["PID"], peak["hybrid"])
        claims.append({"claim": text2, "confirmed": bool(ok),
                       "evidence": f"peak |e_{j}| after {s1:g} s: {listing(peak, ' rad')}"})

    text3 = (f"no overshoot of q_{j} with PID at the {s2:g} s switch" if s2 is not None
             else f"no overshoot of q_{j} with PID at the second switch")
    os_ = values("switch_2", "overshoot_pct") if s2 is not None else None
    if s2 is None:
        claims.append({"claim": text3, "confirmed": False, "evidence": "not tested: compare() had one switch"})
    elif os_ is None:
        claims.append({"claim": text3, "confirmed": False, "evidence": missing("switch_2")})
    else:
        kinds = sorted({str(c[n]["switch_2"].get("overshoot_kind")) for n in names.values()})
        ok = os_["PID"] is not None and os_["PID"] <= no_overshoot_pct
        evidence = (f"overshoot of q_{j} after {s2:g} s ({'/'.join(kinds)}; 'no overshoot' = at most "
                    f"{no_overshoot_pct:g} %): {listing(os_, ' %')}")
        if os_["hybrid"] is not None and os_["MRAC"] is not None:
            evidence += f"; the hybrid's is {'below' if os_['hybrid'] < os_['MRAC'] else 'not below'} MRAC's"
        claims.append({"claim": text3, "confirmed": bool(ok), "evidence": evidence})
    return claims


# -- tables ------------------------------------------------------------------------------------------
def comparison_rows(cmp: dict) -> list[dict]:
    """One row per run of a compare() result, for format_table."""
    rows = []
    s = cmp["switches"]
    for name, per in cmp["controllers"].items():
        a, b = per.get("switch_1") or {}, per.get("switch_2") or {}
        row = {"controller": name, f"peak |e| {s[0]:g}s": a.get("peak_abs_e"),
               f"settling {s[0]:g}s": a.get("settling_time"), f"converge {s[0]:g}s": a.get("convergence_time"),
               f"decay {s[0]:g}s": a.get("decay_time"), f"overshoot % {s[0]:g}s": a.get("overshoot_pct")}
        if len(s) > 1:
            row.update({f"peak |e| {s[1]:g}s": b.get("peak_abs_e"), f"overshoot % {s[1]:g}s": b.get("overshoot_pct")})
        rows.append(row)
    return rows


def _cell(v, floatfmt: str) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return format(v, floatfmt)
    if isinstance(v, (list, tuple)):
        return ", ".join(_cell(x, floatfmt) for x in v)
    return str(v).replace("|", "\\|")


def format_table(rows: list[dict], columns: list[str] | None = None, floatfmt: str = ".4g") -> str:
    """A markdown table (readable as plain text) of a list of dicts; columns default to the keys
    in first-seen order; None prints as n/a, booleans as yes/no."""
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    cells = [[_cell(r.get(c), floatfmt) for c in columns] for r in rows]
    head = [c.replace("|", "\\|") for c in columns]
    width = [max(len(h), *(len(row[i]) for row in cells)) if cells else len(h) for i, h in enumerate(head)]

    def line(values):
        return "| " + " | ".join(v.ljust(w) for v, w in zip(values, width)) + " |"
    return "\n".join([line(head), "|" + "|".join("-" * (w + 2) for w in width) + "|", *map(line, cells)])


def rich_table(rows: list[dict], columns: list[str] | None = None, title: str | None = None,
               floatfmt: str = ".4g"):
    """The same table as a rich.table.Table, for rich.print."""
    from rich.table import Table
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    table = Table(title=title)
    for c in columns:
        table.add_column(c)
    for r in rows:
        table.add_row(*(_cell(r.get(c), floatfmt).replace("\\|", "|") for c in columns))
    return table
