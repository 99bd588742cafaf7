"""Base (identifiable) parameters: theta_b = theta_i + B theta_dep, with Y theta == Y_b theta_b.

The columns of Y are linearly dependent (for RR with theta of eq. 22 the rank is 5 of 9).  The
independent columns are found numerically -- the regressor stacked over random states (at one
generic value of the known geometry L_i, g that a standard-parameter Y depends on), scanned in column
order and kept when they raise the rank (the lowest-index representative of each group, which is
what QR with pivoting finds up to the choice of representative).  The dependencies
Y_dep = Y_b B are then solved exactly: each entry of Y is a polynomial in the state atoms
(sin/cos terms, velocities) with coefficients in the geometry, so Y is a coefficient matrix W over
those monomials, and B solves r independent rows of W_b B = W_dep (B is constant for eq. 22's theta
and depends on L_i, g for the standard one, e.g. Izz1 + L1^2 m2).  Y_dep == Y_b B is then checked
identically.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .regressor import Regressor


@dataclass(frozen=True)
class BaseParameters:
    independent: tuple     # indices (0-based) of the columns of Y kept in Y_b
    B: sp.Matrix           # (r, p - r): Y[:, dependent] == Y_b B
    theta_b: sp.Matrix     # (r, 1) base parameters in terms of theta symbols (and L_i, g)
    Y_b: sp.Matrix         # (n, r) reduced regressor, full column rank


def _independent_columns(Y: sp.Matrix, state: list, geometry: list, samples: int, seed: int) -> list[int]:
    # One generic geometry for all samples (the dependencies hold for fixed L_i, g), many states.
    f = sp.lambdify([*state, *geometry], Y, "numpy")
    rng = np.random.default_rng(seed)
    geo = rng.uniform(0.5, 2.0, len(geometry))
    W = np.vstack([np.asarray(f(*rng.uniform(-3, 3, len(state)), *geo), float) for _ in range(samples)])
    tol = 1e-9 * np.linalg.norm(W, 2)
    keep: list[int] = []
    for k in range(W.shape[1]):
        if np.linalg.matrix_rank(W[:, keep + [k]], tol=tol) > len(keep):
            keep.append(k)
    return keep


def _coefficient_matrix(Y: sp.Matrix, state) -> sp.Matrix:
    """W with one row per (row of Y, monomial in the state atoms), one column per column of Y."""
    atoms = sorted({a for e in Y for a in e.atoms(sp.sin, sp.cos)} | set(state), key=sp.default_sort_key)
    rows: dict = {}
    for r in range(Y.rows):
        for c in range(Y.cols):
            if Y[r, c] == 0:
                continue
            for monom, coeff in sp.Poly(Y[r, c], *atoms).terms():
                rows.setdefault((r, monom), {})[c] = coeff
    keys = sorted(rows, key=str)
    return sp.Matrix(len(keys), Y.cols, lambda i, j: rows[keys[i]].get(j, sp.S.Zero))


def derive_base_parameters(reg: Regressor, state_symbols, geometry=(), samples: int = 40,
                           seed: int = 0) -> BaseParameters:
    Y = reg.Y
    keep = _independent_columns(Y, list(state_symbols), list(geometry), samples, seed)
    dep = [k for k in range(Y.cols) if k not in keep]
    Y_b = Y[:, keep]
    if dep:
        W = _coefficient_matrix(Y, list(state_symbols))
        Wb, Wd = W[:, keep], W[:, dep]
        # r rows of W_b that are independent (numerically, at random geometry), then an exact solve.
        rng = np.random.default_rng(seed + 1)
        at = {s: sp.Rational(int(rng.integers(5, 40)), 10) for s in geometry}
        Wn = np.array(Wb.xreplace(at), dtype=float)
        rows: list[int] = []
        for i in range(Wn.shape[0]):
            if np.linalg.matrix_rank(Wn[rows + [i]]) > len(rows):
                rows.append(i)
            if len(rows) == len(keep):
                break
        B = Wb[rows, :].LUsolve(Wd[rows, :]).applyfunc(sp.factor)
    else:
        B = sp.zeros(len(keep), 0)
    # Exact check of the dependencies: Y_dep - Y_b B must vanish identically.
    residual = (Y[:, dep] - Y_b * B).applyfunc(sp.expand)
    if residual != sp.zeros(*residual.shape):
        residual = residual.applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
        if residual != sp.zeros(*residual.shape):
            raise ArithmeticError(f"the column dependencies did not verify exactly: {residual}")
    theta = reg.theta
    theta_b = (sp.Matrix([theta[i] for i in keep]) + B * sp.Matrix([theta[j] for j in dep])).applyfunc(sp.expand)
    return BaseParameters(tuple(keep), B, theta_b, Y_b)
