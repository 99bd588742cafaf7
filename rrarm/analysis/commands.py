"""The command r(t) = (r1(t), .., rn(t)) into the reference model of a run driven by pulse trains
(paper Fig. 4): the input of W_m(s) = b_m / (s^2 + a_m1 s + a_m0) (eq. 24), whose output y_m is the
desired q_d the controller tracks.  The loop does not store r; it is the reference's own expression
(rrarm.sim.references: signals(t)["r"]), evaluated here at the stored samples, so timeseries.csv
and the figures show exactly the r the run was driven by."""
from __future__ import annotations

import casadi as ca
import numpy as np


def reference_input(result) -> np.ndarray | None:
    """(N, n) r at result.t, or None when the run's reference commands no reference model."""
    reference = (getattr(result, "meta", None) or {}).get("reference")
    if reference is None or not hasattr(reference, "signals"):
        return None
    t = ca.SX.sym("t")
    signals = reference.signals(t)
    if "r" not in signals:
        return None
    r = ca.Function("r", [t], [signals["r"]])
    samples = np.asarray(result.t, float).reshape(1, -1)
    return np.asarray(r.map(samples.shape[1])(samples), float).T
