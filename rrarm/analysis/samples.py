"""Plain JSON values and the sample grid: what every metrics module needs (rrarm.analysis.metrics).

Integrals are trapezoid sums over the stored samples t_0 < ... < t_{N-1}.
"""
from __future__ import annotations

import math

import numpy as np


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


def integral(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Trapezoid integral over axis 0 (0 for a single sample)."""
    if len(t) < 2:
        return np.zeros(np.shape(y)[1:])
    return np.trapezoid(y, t, axis=0)


def time_eps(t: np.ndarray) -> float:
    """Tolerance for comparing a time with the sample times (they are k * dt in floating point)."""
    return 1e-6 * float(np.min(np.diff(t))) if len(t) > 1 else 1e-9
