"""Paper VII.C: PID vs MRAC vs the hybrid on the same pulse reference (Figs. 12-14): the numbers
per switch (compare) and the three statements of the paper checked against them (paper_claims)."""
from __future__ import annotations

import math

import numpy as np

from rrarm.analysis.samples import plain_json, time_eps
from rrarm.analysis.steps import step_response, time_to_stay_within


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
            if not t[0] - time_eps(t) <= s < t[-1] - time_eps(t):
                per[f"switch_{k + 1}"] = None           # the run does not reach this switch
                continue
            resp = step_response(t, q[:, joint], q_d[:, joint], e[:, joint], s, end, tol=tol, min_step=min_step)
            D1 = resp["step"] if D1 is None else D1
            tol_e = e_tol if e_tol is not None else tol * abs(D1)
            eps = time_eps(t)
            sel = (t >= s - eps) & (t < end - eps)
            entry = {"time": s, "window_end": resp["window_end"], "step": resp["step"],
                     "peak_abs_e": resp["peak_abs_e"], "peak_abs_e_time": resp["peak_abs_e_time"],
                     "settling_time": resp["settling_time"], "e_tol": tol_e,
                     "convergence_time": time_to_stay_within(t[sel], e[sel, joint], tol_e, s),
                     "decay_time": time_to_stay_within(t[sel], e[sel, joint], tol * resp["peak_abs_e"], s)}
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


ROLES = ("pid", "mrac", "hybrid")


def roles_of(types: dict) -> dict:
    """{role: label} of the compared runs from their controller types ({label: scenario `type:`}):
    the role each controller's registry entry declares (ControllerEntry.comparison_role); a role
    two runs share, or none has, is left out."""
    from rrarm.control.registry import controllers
    found: dict = {}
    for label, ctype in types.items():
        entry = controllers().get(ctype)
        role = entry.comparison_role if entry is not None else None
        if role is not None:
            found.setdefault(role, []).append(label)
    return {role: labels[0] for role, labels in found.items() if len(labels) == 1}


def _resolve(names, pid, mrac, hybrid) -> tuple[str, str, str]:
    chosen = []
    for role, given in zip(ROLES, (pid, mrac, hybrid)):
        if given is None:
            raise ValueError(f"which run is the {role} one among {list(names)}: pass {role}=NAME (roles_of() "
                             "finds them from the runs' controller types)")
        if given not in names:
            raise ValueError(f"{role}={given!r} is not one of the compared runs {list(names)}")
        chosen.append(given)
    return tuple(chosen)


def _fmt(x) -> str:
    return "n/a" if x is None else f"{x:.4g}"


def paper_claims(cmp: dict, pid: str | None = None, mrac: str | None = None, hybrid: str | None = None,
                 no_overshoot_pct: float = 1.0) -> list[dict]:
    """Check the three statements of paper VII.C against a compare() result.  pid, mrac, hybrid: the
    labels of the runs in those roles (roles_of() reads them from the controllers' registry entries;
    a label's text is never taken for its controller).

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
