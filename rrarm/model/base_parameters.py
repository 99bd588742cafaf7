"""The base (identifiable) parameters theta_b = B_full theta, read from the manifest that the
derivation wrote (generated/rr/manifest.json: 'theta_b', e.g. 'theta1 + theta2 + theta5')."""
from __future__ import annotations

import re
from fractions import Fraction
from functools import lru_cache

import numpy as np

from rrarm.model.generated import manifest


@lru_cache(maxsize=1)
def base_matrix() -> np.ndarray:
    """(5, 9) matrix with theta_b = base_matrix() @ theta (integer coefficients for RR)."""
    rows = manifest()["theta_b"]
    n = len(manifest()["theta"])
    M = np.zeros((len(rows), n))
    for i, expr in enumerate(rows):
        for sign, coef, k in re.findall(r"([+-]?)\s*(?:(\d+(?:/\d+)?)\*)?theta(\d+)", expr.replace(" ", "")):
            value = float(Fraction(coef)) if coef else 1.0   # rationals like 1/2 from the derivation
            M[i, int(k) - 1] += -value if sign == "-" else value
    M.flags.writeable = False      # cached: callers must not change it
    return M


def base_of(theta: np.ndarray) -> np.ndarray:
    """(..., 9) theta -> (..., 5) base parameters."""
    return np.asarray(theta)[..., : base_matrix().shape[1]] @ base_matrix().T
