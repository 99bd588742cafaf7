"""The pieces of the positive-real test (rrarm.stability.positive_real, whose docstring states the
conditions and the method): Z(jw) and Phi(w), the imaginary-axis poles and their residues, the
extended Hamiltonian pencil, the behaviour at infinity, and the margin of Phi."""
from __future__ import annotations

import numpy as np

# Rank decisions on D + D^T, relative to max(1, ||D + D^T||).
_RANK_TOL = 1e-10


def z_jw(A, B, C, D, w):
    """Z(jw) for an array of w: (K, m, m) complex."""
    w = np.atleast_1d(np.asarray(w, dtype=float))
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (w.size, *D.shape)).copy()
    sI_A = 1j * w[:, None, None] * np.eye(n) - A
    return D + C @ np.linalg.solve(sI_A, np.broadcast_to(B, (w.size, *B.shape)))


def phi(A, B, C, D, w):
    """Phi(w) = Z(jw) + Z(jw)^H: (K, m, m) Hermitian."""
    Z = z_jw(A, B, C, D, w)
    return Z + np.conj(np.swapaxes(Z, -1, -2))


def split_off_axis(A, B, C, axis_tol):
    """Split the realization into the part without imaginary-axis poles and the part with them.

    Ordered real Schur form A = U T U^T with the off-axis eigenvalues first, then the Sylvester
    equation T11 X - X T22 + T12 = 0 block-diagonalizes T, so
    Z = D + C1 (sI - T11)^-1 B1 + C2 (sI - T22)^-1 B2. Returns (A1, B1, C1), (A2, B2, C2).
    """
    import scipy.linalg  # imported on use: scipy costs a second at start-up
    T, U, k = scipy.linalg.schur(A, output="real", sort=lambda re, im: abs(re) > axis_tol)
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    if 0 < k < A.shape[0]:
        X = scipy.linalg.solve_sylvester(T11, -T22, -T12)
    else:
        X = np.zeros((k, A.shape[0] - k))
    Bt = U.T @ B
    Ct = C @ U
    # S = [[I, X], [0, I]]: S^-1 T S = diag(T11, T22); B -> S^-1 B, C -> C S.
    B1 = Bt[:k] - X @ Bt[k:]
    C2 = Ct[:, k:] + Ct[:, :k] @ X
    return (T11, B1, Ct[:, :k]), (T22, Bt[k:], C2)


def axis_residues(A2, B2, C2):
    """Check the imaginary-axis poles: simple, with Hermitian PSD residues.

    Returns (ok, reason, w_bad): w_bad is the frequency of a pole whose residue is not Hermitian
    (then Phi is unbounded below next to it), else None. A2 holds only imaginary-axis eigenvalues;
    its eigenvectors give the residue at each distinct pole jw0 as the sum of (C2 v_i)(u_i B2)
    over the eigenvalues in it.
    """
    import scipy.linalg  # imported on use: scipy costs a second at start-up
    lam, V = scipy.linalg.eig(A2)
    if np.linalg.cond(V) > 1e8:
        return False, (
            "A has a Jordan block on the imaginary axis (a multiple pole there), so Z is not PR"
        ), None
    Vinv = np.linalg.inv(V)
    scale = max(1.0, np.abs(lam).max())
    done = np.zeros(lam.size, bool)
    for i in range(lam.size):
        if done[i]:
            continue
        same = np.abs(lam - lam[i]) <= 1e-7 * scale
        done |= same
        K = (C2 @ V[:, same]) @ (Vinv[same] @ B2)  # residue of Z at lam[i]
        size = max(np.abs(K).max(), 1e-300)
        w0 = lam[i].imag
        if np.abs(K - K.conj().T).max() > 1e-7 * size:
            return False, f"the residue of Z at the pole s = {w0:.6g}j is not Hermitian", abs(w0)
        kmin = np.linalg.eigvalsh((K + K.conj().T) / 2).min()
        if kmin < -1e-7 * size:
            return False, (
                f"the residue of Z at the pole s = {w0:.6g}j is not positive semidefinite "
                f"(eigenvalue {kmin:.3g})"
            ), None
    return True, "", None


def pencil_eigs(A, B, C, R, wc):
    """Finite eigenvalues of the extended Hamiltonian pencil of Phi(s) = Z(s) + Z(-s)^T.

    Returns None when the pencil is singular (det Phi(s) = 0 identically, e.g. a rank-one Z).
    wc : frequency scale of the system (largest pole modulus), where regularity is probed.
    """
    import scipy.linalg  # imported on use: scipy costs a second at start-up
    n, m = B.shape
    if n == 0:
        return np.zeros(0, complex)
    M = np.block([
        [A, np.zeros((n, n)), B],
        [np.zeros((n, n)), -A.T, -C.T],
        [C, B.T, R],
    ])
    E = scipy.linalg.block_diag(np.eye(2 * n), np.zeros((m, m)))
    # Regularity: M - s E must be invertible at a generic s. Probe at the system's own frequency
    # scale: for |s| >> ||M|| the singular E would dominate and look rank deficient.
    for s0 in (0.37 + 1.13j, -0.71 + 0.29j):
        sv = np.linalg.svd(M - s0 * wc * E, compute_uv=False)
        if sv[-1] <= 1e-12 * sv[0]:
            return None
    alpha, beta = scipy.linalg.eig(M, E, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta[finite]
    return lam[np.isfinite(lam)]


def null_split(R):
    """Range / null space of the symmetric R = D + D^T: (U1, R1, U2)."""
    r, U = np.linalg.eigh(R)
    keep = r > _RANK_TOL * max(1.0, np.abs(r).max())
    return U[:, keep], np.diag(r[keep]), U[:, ~keep]


def limit_at_infinity(A, B, C, U1, R1, U2):
    """Smallest eigenvalue of L = lim w^2 Phi on ker(D + D^T) (condition iii), or None.

    From the Markov expansion Phi(w) = R + sum_k M_k / (jw)^k, M_k = H_k + (-1)^k H_k^T,
    H_k = C A^(k-1) B: on U2 the 1/w term is U2^T M_1 U2 / j (must vanish, otherwise Phi is
    indefinite for large w and w^2 Phi diverges: -inf), and a Schur complement against the R1
    block gives L = -U2^T M_2 U2 - S R1^-1 S^T with S = U2^T M_1 U1.
    """
    if U2.shape[1] == 0:
        return None
    if A.shape[0] == 0:
        return 0.0
    H1 = C @ B
    H2 = C @ A @ B
    M1 = H1 - H1.T
    M2 = H2 + H2.T
    size = max(np.abs(C).max() * np.abs(B).max(), 1e-300)
    if np.abs(U2.T @ M1 @ U2).max() > 1e-9 * size:
        return -np.inf
    S = U2.T @ M1 @ U1
    L = -U2.T @ M2 @ U2
    if S.size:
        L = L - S @ np.linalg.solve(R1, S.T)
    return float(np.linalg.eigvalsh((L + L.T) / 2).min())



def merge(w, wc):
    """Sorted frequencies with near-duplicates merged.

    A touch point (double root of det Phi) splits numerically into a pair about sqrt(eps) apart.
    """
    out = []
    for x in np.sort(w):
        if not out or x - out[-1] > 1e-6 * x + np.sqrt(np.finfo(float).eps) * wc:
            out.append(float(x))
    return tuple(out)


def phi_margin(f, grid_s, grid_k, feedthrough):
    """inf over [0, oo] of lambda_min(Phi(w)): grids, then minimize_scalar near the best point.

    f maps an array of w to lambda_min(Phi(w)). The value at w = oo is lambda_min(D + D^T).
    """
    import scipy.optimize  # imported on use: scipy costs a second at start-up
    grid = np.unique(np.concatenate([grid_s, grid_k]))
    vals = f(grid)
    i = int(np.argmin(vals))
    best_w, best = float(grid[i]), float(vals[i])
    if 0 < i < grid.size - 1 and grid[i - 1] > 0:
        # Interior minimum: refine in log w between the neighbours.
        res = scipy.optimize.minimize_scalar(
            lambda u: f(10.0**u)[0],
            bounds=(np.log10(grid[i - 1]), np.log10(grid[i + 1])),
            method="bounded", options={"xatol": 1e-10},
        )
        if res.fun < best:
            best_w, best = float(10.0**res.x), float(res.fun)
    elif i < grid.size - 1:
        res = scipy.optimize.minimize_scalar(
            lambda w: f(w)[0], bounds=(grid[max(i - 1, 0)], grid[i + 1]),
            method="bounded", options={"xatol": 1e-12 * max(1.0, grid[i + 1])},
        )
        if res.fun < best:
            best_w, best = float(res.x), float(res.fun)
    if feedthrough < best:
        return feedthrough, np.inf
    return best, best_w
