"""Ordinary and weighted least squares on the base parameters and joint terms, from the compressed
regressor (rrarm.identify.regressor): the estimate, its standard errors and the condition number
(docs/identification.md "Least squares").

    OLS:  x = argmin sum_j ||W_j x - tau_j||^2,  sigma^2 = ||r||^2 / (n N - p),
          cov(x) = sigma^2 (W^T W)^-1
    WLS:  sigma_j^2 = ||W_j x_OLS - tau_j||^2 / (N - p) per joint (Gautier & Poignet 2001), then
          x = argmin sum_j ||W_j x - tau_j||^2 / sigma_j^2,  cov(x) = (sum_j W_j^T W_j / sigma_j^2)^-1

Everything is solved on the stacked triangular factors (QR, never the normal equations), so the
noise-free estimate is exact to rounding times the condition number.  Identifiability is decided
on the column-equilibrated regressor (each column scaled to unit norm, which makes the test
independent of units): a zero column, or a singular value below RANK_TOL of the largest, is a
rank-deficient trajectory, and NotIdentifiable names the parameters in the null space.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular

from rrarm.identify.regressor import Compressed

RANK_TOL = 1e-6           # of the scaled singular values (the Gram matrices resolve them to ~1e-8)
SIGMA_FLOOR = 1e-7         # relative to a joint's RMS torque
NULL_SHOWN = 1e-6          # a parameter is named when its share of a null vector exceeds this


class NotIdentifiable(ValueError):
    """The trajectory does not excite every parameter; names them."""

    def __init__(self, names: list[str], reason: str):
        self.names = names
        super().__init__(reason)


@dataclass(frozen=True)
class Estimate:
    x: np.ndarray                 # (p,) base parameters then joint terms
    std: np.ndarray               # (p,) standard errors
    sigma: np.ndarray             # (n,) noise standard deviation per joint (from the residuals)
    condition: float              # cond(W), the stacked regressor as it is
    condition_scaled: float       # cond of W with unit-norm columns
    R: np.ndarray                 # (p, p) weighted triangular factor: ||R x - z||^2 + rho^2 is the cost
    z: np.ndarray                 # (p,)
    rho: float
    weighted: bool

    @property
    def relative_std(self) -> np.ndarray:
        """std / |x| (inf where x = 0)."""
        with np.errstate(divide="ignore"):
            return self.std / np.abs(self.x)


def _stack(R: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(R, z, rho) of the QR factorisation of the joints' factors stacked with the weights."""
    p = R.shape[1] - 1
    A = np.concatenate([R[j] * weights[j] for j in range(R.shape[0])])
    top = np.linalg.qr(A, mode="r")
    if top.shape[0] < p + 1:
        top = np.vstack([top, np.zeros((p + 1 - top.shape[0], p + 1))])
    return top[:p, :p], top[:p, p], float(abs(top[p, p]))


def check_identifiable(comp: Compressed, names: list[str]) -> tuple[float, float]:
    """(cond, scaled cond) of the stacked regressor, or NotIdentifiable."""
    p = len(names)
    Rw, _, _ = _stack(comp.R, np.ones(comp.R.shape[0]))
    if comp.samples * comp.R.shape[0] < p:
        raise NotIdentifiable(list(names), f"{comp.samples} samples give {comp.samples * comp.R.shape[0]} "
                              f"equations, fewer than the {p} parameters")
    norms = np.linalg.norm(Rw, axis=0)
    zero = [names[k] for k in range(p) if norms[k] <= 1e-300 or norms[k] < 1e-7 * norms.max()]
    if zero:
        raise NotIdentifiable(zero, f"not identifiable from this trajectory (their columns are zero): "
                              f"{', '.join(zero)}")
    scaled = Rw / norms
    s, Vt = np.linalg.svd(scaled)[1:]
    if s[-1] < RANK_TOL * s[0]:
        null = Vt[s < RANK_TOL * s[0]]
        share = np.sqrt((null ** 2).sum(axis=0))
        named = [names[k] for k in range(p) if share[k] > NULL_SHOWN]
        raise NotIdentifiable(named, f"the trajectory leaves {len(null)} combination(s) unexcited (rank "
                              f"{p - len(null)} of {p}): only combinations of {', '.join(named)} are seen")
    sv = np.linalg.svd(Rw, compute_uv=False)
    return float(sv[0] / sv[-1]), float(s[0] / s[-1])


def ordinary(comp: Compressed, names: list[str]) -> Estimate:
    n, p = comp.R.shape[0], len(names)
    cond, cond_s = check_identifiable(comp, names)
    R, z, rho = _stack(comp.R, np.ones(n))
    x = solve_triangular(R, z)
    dof = max(n * comp.samples - p, 1)
    sigma_all = rho / np.sqrt(dof)
    Rinv = solve_triangular(R, np.eye(p))
    std = sigma_all * np.linalg.norm(Rinv, axis=1)
    sigma = comp.residual_norms(x) / np.sqrt(max(comp.samples - p, 1))
    return Estimate(x, std, sigma, cond, cond_s, R, z, rho, False)


def weighted(comp: Compressed, names: list[str], ols: Estimate | None = None) -> Estimate:
    ols = ols if ols is not None else ordinary(comp, names)
    p = len(names)
    # A joint's noise is never taken below SIGMA_FLOOR of its RMS torque: noise-free data leaves
    # residuals of rounding (of the Gram matrices, rrarm.identify.regressor), whose ratios mean nothing.
    rms = np.linalg.norm(comp.R[:, :, -1], axis=1) / np.sqrt(max(comp.samples, 1))
    sigma = np.maximum(ols.sigma, np.maximum(SIGMA_FLOOR * rms, 1e-300))
    R, z, rho = _stack(comp.R, 1.0 / sigma)
    x = solve_triangular(R, z)
    Rinv = solve_triangular(R, np.eye(p))
    std = np.linalg.norm(Rinv, axis=1)
    return Estimate(x, std, sigma, ols.condition, ols.condition_scaled, R, z, rho, True)
