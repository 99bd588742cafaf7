"""Input conversion for the positive-real test (rrarm.stability.positive_real): a TransferFunction,
StateSpace or (A, B, C, D) tuple -> checked float arrays of Z(s) = D + C (sI - A)^-1 B."""
from __future__ import annotations

import numpy as np


def check_abcd(A, B, C, D):
    """Float arrays with consistent shapes; Z must be square and finite."""
    A, B, C, D = (np.atleast_2d(np.asarray(X, dtype=float)) for X in (A, B, C, D))
    if A.size == 0:
        # A static Z = D: zero states, keep the other shapes consistent.
        A = np.zeros((0, 0))
        B = B.reshape(0, D.shape[1]) if B.size == 0 else B
        C = C.reshape(D.shape[0], 0) if C.size == 0 else C
    n = A.shape[0]
    p, m = D.shape
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if B.shape != (n, m) or C.shape != (p, n):
        raise ValueError(
            f"inconsistent shapes: A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}; "
            f"need A (n, n), B (n, m), C (p, n), D (p, m)"
        )
    if p != m:
        raise ValueError(
            f"Z(s) must be square for a positive-real test: it has {p} outputs and {m} inputs"
        )
    if m == 0:
        raise ValueError("Z(s) has no inputs")
    for name, X in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(X)):
            raise ValueError(f"{name} contains NaN or Inf")
    return A, B, C, D


def tf_to_abcd(G):
    """Realize a (MIMO) TransferFunction entry by entry.

    python-control converts MIMO transfer functions only with slycot, so each entry is realized
    with control.tf2ss and the realizations are stacked block-diagonally (entry (i, j) is driven
    by input j and read by output i). The result is not minimal for MIMO Z, but its extra modes
    are copies of the entries' poles, so they change neither stability nor Phi. Common factors
    of an entry are not cancelled: they become hidden modes, which count for stability (module
    docstring); call G.minreal() first when the cancelled Z is meant.
    """
    import control  # python-control: over a second to import, needed here only
    p, m = G.noutputs, G.ninputs
    if p != m:
        raise ValueError(
            f"Z(s) must be square for a positive-real test: it has {p} outputs and {m} inputs"
        )
    for i in range(p):
        for j in range(m):
            num = np.trim_zeros(np.atleast_1d(G.num_list[i][j]).astype(float), "f")
            den = np.trim_zeros(np.atleast_1d(G.den_list[i][j]).astype(float), "f")
            if num.size > den.size:
                raise ValueError(
                    f"Z(s) is improper: entry ({i}, {j}) has numerator degree {num.size - 1} > "
                    f"denominator degree {den.size - 1}; eq. 26 needs a proper "
                    f"Z(s) = D + C (sI - A)^-1 B"
                )
    blocks = []
    for i in range(p):
        for j in range(m):
            # No minreal here: its default tolerance (~1.5e-5 |z|) cancels lightly damped
            # pole-zero pairs that decide the verdict.
            gij = control.tf(G.num_list[i][j], G.den_list[i][j])
            blocks.append((i, j, control.tf2ss(gij)))
    n = sum(s.nstates for _, _, s in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    C = np.zeros((p, n))
    D = np.zeros((p, m))
    k = 0
    for i, j, s in blocks:
        r = slice(k, k + s.nstates)
        A[r, r] = s.A
        B[r, j] = s.B[:, 0]
        C[i, r] = s.C[0, :]
        D[i, j] = s.D[0, 0]
        k += s.nstates
    return A, B, C, D


def as_abcd(sys):
    """(A, B, C, D) float arrays of a TransferFunction, StateSpace or (A, B, C, D) tuple.

    Raises ValueError for an improper transfer function, a non-square system, a discrete-time
    system, inconsistent shapes or non-finite entries; TypeError for anything else.
    """
    import control  # python-control: over a second to import, needed here only
    if isinstance(sys, control.TransferFunction):
        if not sys.isctime():
            raise ValueError("positive realness is tested here for continuous-time systems only")
        return check_abcd(*tf_to_abcd(sys))
    if isinstance(sys, control.StateSpace):
        if not sys.isctime():
            raise ValueError("positive realness is tested here for continuous-time systems only")
        return check_abcd(sys.A, sys.B, sys.C, sys.D)
    if isinstance(sys, (tuple, list)) and len(sys) == 4:
        return check_abcd(*sys)
    raise TypeError(
        f"expected a control.TransferFunction, a control.StateSpace or an (A, B, C, D) tuple, "
        f"got {type(sys).__name__}"
    )
