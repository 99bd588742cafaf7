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
    ok: bool

    def __str__(self) -> str:
        return f"{'ok  ' if self.ok else 'FAIL'} {self.name} = {self.value:.3g} (bound {self.bound:.3g})"


def check_expect(expect, result) -> list[Check]:
    out = []
    if expect.max_abs_e_after is not None:
        t0, bound = expect.max_abs_e_after
        window = result.t >= t0
        value = float(np.abs(result.e[window]).max()) if window.any() else float("nan")
        out.append(Check(f"max |e| after {t0:g} s", value, bound, bool(value <= bound)))
    if expect.base_rel_error_below is not None:
        value = base_parameter_relative_error(result)
        out.append(Check("final base-parameter relative error", value, expect.base_rel_error_below,
                         bool(value <= expect.base_rel_error_below)))
    if expect.max_abs_tau_below is not None:
        value = float(np.abs(result.tau).max())
        out.append(Check("max |tau|", value, expect.max_abs_tau_below, bool(value <= expect.max_abs_tau_below)))
    # Operational-space and force control (nan when the run lacks the signals: not a pass).
    for field, what, error in (("max_abs_task_e_after", "max |x - x_d|", result.x_e),
                               ("max_abs_force_e_after", "max |f_e - f_d|", result.force_error)):
        if getattr(expect, field, None) is not None:
            t0, bound = getattr(expect, field)
            window = result.t >= t0
            value = float(np.abs(error[window]).max()) if error is not None and window.any() else float("nan")
            out.append(Check(f"{what} after {t0:g} s", value, bound, bool(value <= bound)))
    return out


def base_parameter_relative_error(result) -> float:
    """|theta_b_hat - theta_b| / |theta_b| at the end of the run, as in metrics.json (nan without
    theta_hat)."""
    history = base_error_history(result)
    return float("nan") if history is None else float(history[-1])
