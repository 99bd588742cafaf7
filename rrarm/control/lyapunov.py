"""The Lyapunov equation A^T P + P A = -Q, which the linear MRAC law (control/linear_mrac.py) and
the hyperstability checks (stability/) both need: kept in the lower of the two layers."""
from __future__ import annotations

import numpy as np


def lyapunov_P(A, Q=None) -> np.ndarray:
    """P = P^T > 0 solving A^T P + P A = -Q.

    A : (n, n) Hurwitz; Q : (n, n) symmetric positive definite, identity by default.
    scipy's solve_continuous_lyapunov(a, q) solves a X + X a^H = q, hence a = A^T, q = -Q.
    Raises ValueError when the shapes disagree, Q is not symmetric positive definite, A is not
    Hurwitz, or the computed P is not positive definite (for Q > 0 the same thing, numerically).
    """
    import scipy.linalg  # imported on use: scipy costs a second at start-up
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    Q = np.eye(n) if Q is None else np.atleast_2d(np.asarray(Q, dtype=float))
    if Q.shape != (n, n):
        raise ValueError(f"Q must have shape {(n, n)}, got {Q.shape}")
    if not np.allclose(Q, Q.T) or np.linalg.eigvalsh((Q + Q.T) / 2).min() <= 0:
        raise ValueError("Q must be symmetric positive definite")
    lam_A = np.linalg.eigvals(A)
    if np.any(lam_A.real >= 0):
        # Also avoids the singular case (two eigenvalues adding to 0), which scipy "solves" by
        # perturbing the coefficients.
        raise ValueError(
            f"A is not Hurwitz (eigenvalues {lam_A}): no P > 0 solves A^T P + P A = -Q"
        )
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    P = (P + P.T) / 2
    lam = np.linalg.eigvalsh(P)
    # With Q > 0 and A Hurwitz, P > 0 (Lyapunov's theorem): a failure here is numerical.
    if not np.all(np.isfinite(P)) or lam.min() <= 0:
        raise ValueError(
            f"P is not positive definite (smallest eigenvalue {lam.min():.3g}): A is not Hurwitz "
            f"to working precision (eigenvalues {lam_A})"
        )
    return P
