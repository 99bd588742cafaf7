"""The metric names a sweep may collect: dotted paths into SimResult.metrics() (the contents of
metrics.json, rrarm/analysis/metrics.py), ending at a number."""
from __future__ import annotations

import math

from rrarm.scenario import paths

_JOINT = ("iae", "ise", "rms_e", "max_abs_e", "max_abs_e_settled", "rms_edot", "max_abs_tau", "rms_tau")
_PARAMS = ("error_norm", "relative_error")
# First key -> what may follow it ((index, key) for a list of dicts, key for a dict, () for a number).
_KNOWN = {
    "max_abs_e_settled": (), "samples": (), "settle_window": (),
    "joints": ("index", _JOINT),
    "segments": ("index", ("max_abs_e_settled", "joints", "parameters_start", "parameters_end")),
    "theta": (_PARAMS,), "base_parameters": (_PARAMS + ("relative_error_initial",),),
    "steps": ("index", ("overshoot_pct", "settling_time", "peak_abs_e", "final", "step")),
    "task_space": (("max_abs_x_e_settled", "max_norm_x_e_settled", "axes"),),
    "force": (("max_abs_force_error", "max_abs_force_error_settled", "rms_force_error"),),
}


def check_metric(name: str) -> None:
    """ValueError (one line) unless `name` is a path into the metrics of a run.  Whether a run has
    it (theta only for adaptive controllers, segments only with events) is seen per run: NaN."""
    parts = paths.parse(name)
    head = parts[0]
    if head not in _KNOWN:
        raise ValueError(f"unknown metric {name!r}: it starts with one of {', '.join(_KNOWN)}")
    shape, rest = _KNOWN[head], parts[1:]
    if shape == () and rest:
        raise ValueError(f"metric {name!r}: {head} is a number")
    if shape and shape[0] == "index":
        if not rest or not isinstance(rest[0], int):
            raise ValueError(f"metric {name!r}: {head} is a list; name an entry, e.g. {head}[0].{shape[1][0]}")
        rest = rest[1:]
        keys = shape[1]
    elif shape:
        keys = shape[0]
    if shape and (not rest or rest[0] not in keys):
        raise ValueError(f"metric {name!r}: after {paths.text(parts[:len(parts) - len(rest)])} give one of "
                         f"{', '.join(keys)}")


def value_of(metrics: dict, name: str) -> float:
    """The number at `name` in a run's metrics; NaN where the run has none (None, missing)."""
    found, value = paths.lookup(metrics, paths.parse(name))
    if not found or value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)
