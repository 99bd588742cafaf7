"""A scenario's `expect:` bounds, checked on a SimResult (so every scenario is a regression test)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrarm.analysis.metrics import base_error_history


@dataclass(frozen=True)
class Check:
    name: str
    value: float
    bound: float
    ok: bool | None           # None: not applicable, the run ends before the bound's window starts
    field: str = ""           # the bound's key in the scenario's expect: block (max_abs_e_after, ...)

    def __str__(self) -> str:
        return f"{verdict(self.ok)} {self.name} = {self.value:.3g} (bound {self.bound:.3g})"


def verdict(ok: bool | None) -> str:
    return {True: "ok  ", False: "FAIL", None: "n/a "}[ok]


def _window_check(field: str, name: str, t0: float, bound: float, t: np.ndarray, error) -> Check:
    """max |error| over t >= t0 against bound; n/a when the run ends before t0 (a shorter
    --t-final than the scenario's expect: windows), nan and a failure when it lacks the signal."""
    if t[-1] < t0:
        return Check(name, float("nan"), bound, None, field)
    window = t >= t0
    value = float(np.abs(error[window]).max()) if error is not None and window.any() else float("nan")
    return Check(name, value, bound, bool(value <= bound), field)


def check_expect(expect, result) -> list[Check]:
    out = []
    if expect.max_abs_e_after is not None:
        t0, bound = expect.max_abs_e_after
        out.append(_window_check("max_abs_e_after", f"max |e| after {t0:g} s", t0, bound, result.t, result.e))
    if expect.base_rel_error_below is not None:
        value = base_parameter_relative_error(result)
        out.append(Check("final base-parameter relative error", value, expect.base_rel_error_below,
                         bool(value <= expect.base_rel_error_below), "base_rel_error_below"))
    if expect.max_abs_tau_below is not None:
        value = float(np.abs(result.tau).max())
        out.append(Check("max |tau|", value, expect.max_abs_tau_below, bool(value <= expect.max_abs_tau_below),
                         "max_abs_tau_below"))
    # Operational-space and force control (nan when the run lacks the signals: not a pass).
    for field, what, error in (("max_abs_task_e_after", "max |x - x_d|", result.x_e),
                               ("max_abs_force_e_after", "max |f_e - f_d|", result.force_error)):
        if getattr(expect, field, None) is not None:
            t0, bound = getattr(expect, field)
            out.append(_window_check(field, f"{what} after {t0:g} s", t0, bound, result.t, error))
    return out


def base_parameter_relative_error(result) -> float:
    """|theta_b_hat - theta_b| / |theta_b| at the end of the run, as in metrics.json (nan without
    theta_hat)."""
    history = base_error_history(result)
    return float("nan") if history is None else float(history[-1])
