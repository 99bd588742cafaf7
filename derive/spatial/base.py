"""Base (identifiable) parameters of a spatial chain, found numerically:
theta_b = theta[independent] + B theta[dependent], Y theta == Y_b theta_b, Y_b = Y[:, independent].

The regressor Y (numbers: a compiled CasADi Function) is stacked over random states; its numerical
rank r is the number of base parameters (SVD with the tolerance 1e-9 |W|_2: QR with column pivoting
gives the same r, see tests/spatial).  The independent columns are the lowest-index ones that
raise the rank, scanned in column order (QR with pivoting finds the same groups, up to the choice
of representative), so the names stay those of theta.  B solves W_b B = W_dep in least squares;
its entries are rounded where exact (|B| < 1e-10 to 0; within 1e-10 of a fraction k/12 to it; else
12 significant digits), and Y_dep == Y_b B is then checked at fresh states (1e-9 relative to the
size of Y_b B: B reaches 1e4 on a 7-joint arm with 5 cm offsets).  The
geometry is fixed by the description (the DH a, d, alpha are not parameters here), so B is numbers.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class BaseParameters:
    independent: tuple      # column indices (0-based) of Y kept in Y_b
    dependent: tuple
    B: np.ndarray           # (r, len(dependent)): Y[:, dependent] == Y_b B
    rank: int

    def matrix(self, n_theta: int) -> np.ndarray:
        """(r, n_theta) with theta_b = M theta."""
        M = np.zeros((len(self.independent), n_theta))
        for row, k in enumerate(self.independent):
            M[row, k] = 1.0
        if self.dependent:
            M[:, list(self.dependent)] = self.B
        return M

    def expressions(self, n_theta: int) -> list[str]:
        """theta_b as text in theta1.. (rrarm.model.base_parameters parses these)."""
        out = []
        for row in self.matrix(n_theta):
            terms = []
            for k, b in enumerate(row):
                if b == 0:
                    continue
                coeff = "" if b in (1, -1) else f"{abs(b):.12g}*"
                terms.append(("- " if b < 0 else "+ ") + f"{coeff}theta{k + 1}")
            text = " ".join(terms)
            out.append(text[2:] if text.startswith("+ ") else "-" + text[2:])
        return out


def _stack(Y: ca.Function, n: int, samples: int, rng) -> np.ndarray:
    return np.vstack([np.array(Y(*rng.uniform(-np.pi, np.pi, (4, n)))) for _ in range(samples)])


def _rounded(x: float) -> float:
    if abs(x) < 1e-10:
        return 0.0
    f = Fraction(x).limit_denominator(12)
    if abs(float(f) - x) < 1e-10:
        return float(f)
    return float(f"{x:.12g}")


def base_parameters(Y: ca.Function, n: int, samples: int = 30, seed: int = 0) -> BaseParameters:
    """Y(q, qd, qrd, qrdd) -> (n, p) a Function of the state only."""
    rng = np.random.default_rng(seed)
    W = _stack(Y, n, samples, rng)
    tol = 1e-9 * np.linalg.norm(W, 2)
    rank = int(np.linalg.matrix_rank(W, tol=tol))
    keep: list[int] = []
    for k in range(W.shape[1]):
        if np.linalg.matrix_rank(W[:, keep + [k]], tol=tol) > len(keep):
            keep.append(k)
        if len(keep) == rank:
            break
    dep = [k for k in range(W.shape[1]) if k not in keep]
    if dep:
        B, *_ = np.linalg.lstsq(W[:, keep], W[:, dep], rcond=None)
        B = np.vectorize(_rounded)(B)
    else:
        B = np.zeros((len(keep), 0))
    # The dependencies at states the fit has not seen.
    check = _stack(Y, n, 10, np.random.default_rng(seed + 1))
    residual = np.abs(check[:, dep] - check[:, keep] @ B).max() if dep else 0.0
    scale = np.abs(check).max() * max(1.0, np.abs(B).max() if dep else 0.0)
    if residual > 1e-9 * max(1.0, scale):
        raise ArithmeticError(f"the base-parameter combinations do not hold at fresh states (residual {residual:.3g} "
                              f"of {scale:.3g}): the geometry spans too many orders of magnitude")
    return BaseParameters(tuple(keep), tuple(dep), B, rank)
