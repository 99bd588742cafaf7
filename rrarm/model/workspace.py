"""The RR arm's workspace and its singular configurations, for checking a desired end-effector
path before a run.

The tip reaches |x| in [|L1 - L2|, L1 + L2]; det J = L1 L2 sin q2 vanishes exactly on the two
boundary circles: |x| = L1 + L2 (arm stretched, q2 = 0) and |x| = |L1 - L2| (arm folded,
q2 = pi).  So the distance of a point from the singular configurations, measured in the plane,
is its radial distance to the nearer boundary circle,

    d(x) = min(L1 + L2 - |x|, |x| - |L1 - L2|),

and near the outer circle |sin q2| ~ sqrt(2 (L1 + L2) d / (L1 L2)) (for the paper's arm and
d = 0.05 m: q2 ~ 0.55 rad, |sin q2| ~ 0.5).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np


def sample_path(path, t_final: float, spacing: float, max_samples: int = 400_001) -> tuple[np.ndarray, np.ndarray]:
    """(t, x_d) of a CasADi path t -> x_d (2,) sampled every `spacing` s on [0, t_final]
    (fewer samples if that would exceed max_samples), both ends included."""
    n = min(max_samples, max(2, int(math.ceil(t_final / spacing)) + 1))
    t = np.linspace(0.0, t_final, n)
    ts = ca.SX.sym("t")
    f = ca.Function("path", [ts], [ca.densify(path(ts))])
    x = np.array(f.map(n)(t[None, :])).T
    return t, x


def check_path(t: np.ndarray, x: np.ndarray, L1: float, L2: float, min_distance: float) -> str | None:
    """None if every sample of the path x (N, 2) lies inside the workspace at least min_distance
    [m] from the singular circles; else one line naming the first offending time and point
    (a sample outside the workspace is reported before one that is only close)."""
    r = np.hypot(x[:, 0], x[:, 1])
    outer, inner = L1 + L2, abs(L1 - L2)
    outside = (r > outer) | (r < inner)

    def point(k):
        return f"t = {t[k]:.4g} s: x_d = ({x[k, 0]:.4g}, {x[k, 1]:.4g}) m, |x_d| = {r[k]:.4g} m"

    if outside.any():
        k = int(np.argmax(outside))
        side = (f"> L1 + L2 = {outer:.4g} m" if r[k] > outer else f"< |L1 - L2| = {inner:.4g} m")
        return f"the desired end-effector path leaves the workspace at {point(k)} {side}"
    d_out, d_in = outer - r, r - inner
    near = np.minimum(d_out, d_in) < min_distance
    if near.any():
        k = int(np.argmax(near))
        if d_out[k] <= d_in[k]:
            where = f"the singular circle |x| = L1 + L2 = {outer:.4g} m (arm stretched, q2 = 0)"
        else:
            where = f"the singular circle |x| = |L1 - L2| = {inner:.4g} m (arm folded, q2 = pi)"
        return (f"the desired end-effector path passes within {min_distance:g} m of a singular configuration "
                f"at {point(k)}, {min(d_out[k], d_in[k]):.3g} m from {where}")
    return None
