"""Positive-real (PR) and strictly-positive-real (SPR) tests of a square Z(s) (paper eq. 26).

    Z(s) = D + C (sI - A)^-1 B,     A : (n, n), B : (n, m), C : (m, n), D : (m, m)

and its Hermitian part on the imaginary axis

    Phi(w) = Z(jw) + Z(jw)^H                                    (m, m), Hermitian

Definitions used here (continuous time, real rational, proper, square):

- PR: every pole of Z in Re s <= 0; poles on the imaginary axis simple, with Hermitian positive
  semidefinite residues; Phi(w) >= 0 at every real w that is not a pole.
- SPR (Tao & Ioannou, IEEE TAC 33(12), 1988; Narendra & Taylor 1973): Z(s - eps) is PR for some
  eps > 0. In the frequency domain this is
    (i)   A Hurwitz (all poles in Re s < 0);
    (ii)  Phi(w) > 0 for all real w;
    (iii) behaviour at infinity: D + D^T > 0, or, when D + D^T is singular with null space U2
          (columns) and range U1 (R1 = U1^T (D + D^T) U1 > 0), the limit
              L = lim_{w->oo} w^2 * [Schur complement of Phi(w) on U2]
                = -U2^T (CAB + (CAB)^T) U2 - S R1^-1 S^T,   S = U2^T (CB - (CB)^T) U1,
          exists (U2^T (CB - (CB)^T) U2 = 0) and is positive definite. Since
          det Phi(w) = det(R1) det(L) / w^(2 rho) + ..., rho = dim U2, this is the matrix condition
          lim w^(2 rho) det Phi(w) > 0 of Corless & Shorten (IEEE TAC 55(8), 2010); for D = 0 it is
          Tao-Ioannou's lim w^2 Phi(w) > 0, for a SISO Z with relative degree one lim w^2 Re Z > 0.
  Condition (iii) is not implied by (i)-(ii): (s + 3)/((s + 1)(s + 2)) has Re Z(jw) = 6/|den|^2 > 0
  for every w, but w^2 Re Z(jw) -> 0, and Z(s - eps) is not PR for any eps > 0.

The verdict is about the realization (A, B, C, D) as given: stability is read off eig(A), so an
unstable or imaginary-axis mode that B or C hides still counts, as it does for the KYP lemma and
for the hyperstability of the state-space block B_1 of paper Fig. 7. Poles on the imaginary axis
are accepted for PR only when A is diagonalizable there (a Jordan block is reported as a multiple
pole, even if B and C hide the nilpotent part).

Method. Two independent tests of the sign of Phi, sharing the pole and infinity conditions above:

1. KYP / Hamiltonian. By the Kalman-Yakubovich-Popov lemma the frequency-domain inequality is
   equivalent to an LMI in P = P^T; instead of solving the LMI we use its frequency-domain dual:
   det Phi(w) = 0 exactly where the extended Hamiltonian pencil
       M - s E,  M = [[A, 0, B], [0, -A^T, -C^T], [C, B^T, D + D^T]],  E = diag(I, I, 0)
   of Phi(s) = Z(s) + Z(-s)^T has the eigenvalue s = jw. (When D + D^T > 0 the finite eigenvalues
   are those of the Hamiltonian matrix
       [[A - B R^-1 C, -B R^-1 B^T], [C^T R^-1 C, -(A - B R^-1 C)^T]],  R = D + D^T;
   the pencil also covers D + D^T singular, e.g. strictly proper Z.) Between consecutive such
   frequencies the inertia of Phi cannot change, so Phi is checked at every candidate frequency
   (the imaginary part of every finite pencil eigenvalue, a superset of the crossings), between them
   and beyond the last: a finite set of points that is exhaustive for the sign question.
2. Sweep. Phi on w = 0 and a dense logarithmic grid around the poles, the minimum refined with
   scipy.optimize.minimize_scalar. A grid cannot prove strictness near w = oo, so it is judged
   with the same condition (iii).

Signs are judged on the congruent Phi_n(w) = T(w) Phi(w) T(w),
T(w) = U1 U1^T + sqrt(1 + (w/wc)^2) U2 U2^T (wc = largest pole modulus), which stays bounded away
from 0 for an SPR strictly proper Z instead of decaying like 1/w^2; a congruence keeps the
inertia, so the verdicts are about Phi itself. The tolerance is relative:
``tol * max_w ||Phi_n(w)||``. ``margin`` is reported on Phi itself, unnormalized.

python-control's ``control.ispassive`` / ``control.solve_passivity_LMI`` (they need cvxopt, which
rrarm does not require) solve the non-strict LMI [[A^T P + P A, P B - C^T], [., -(D + D^T)]] <= 0
with P >= 0. That is passivity, i.e. PR-ness, never strictness: the SPR 1/(s+1), the lossless 1/s
and (s+3)/((s+1)(s+2)) (Phi > 0 at every finite w, yet condition iii fails) all pass alike. Its
verdict is ``solve_passivity_LMI(...) is not None``: the SDP solver's status is not inspected, so
borderline or badly scaled systems get whatever point the solver stopped at (python-control
issue #761 is about exactly that ill-conditioning). Pass ``lmi=True`` to record its answer in
``lmi_pr``; the tests compare it with ``is_pr`` when cvxopt is installed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The realization and the frequency-domain pieces live beside this module; positive_real() below
# composes them into the two tests and the verdict.
from rrarm.stability.pr_conditions import (axis_residues, limit_at_infinity, merge, null_split,
                                           pencil_eigs, phi, phi_margin, split_off_axis)
from rrarm.stability.pr_realization import as_abcd

__all__ = ["PositiveRealResult", "as_abcd", "positive_real"]

# An eigenvalue of (balanced) A is on the imaginary axis when |Re| <= _AXIS_TOL * max(1, ||A||).
_AXIS_TOL = 1e-9
# Sweep: w = 0 plus a log grid from (slowest pole)/10^_DECADES to (fastest pole)*10^_DECADES.
_DECADES = 3


@dataclass(frozen=True)
class PositiveRealResult:
    """Verdict of `positive_real` on Z(s) = D + C (sI - A)^-1 B.

    is_pr, is_spr : the verdicts; True only when both the KYP/Hamiltonian test and the sweep agree.
    margin        : inf over w in [0, oo] of the smallest eigenvalue of Phi(w) = Z(jw) + Z(jw)^H
                    (for a strictly proper Z it is at most 0, attained at w = oo). With poles on
                    the imaginary axis, of the off-axis part (the rest adds nothing to Phi when
                    its residues are Hermitian; -inf when one is not).
    w_min         : rad/s where margin is attained (np.inf: the infimum is the limit w -> oo).
    hurwitz       : all eigenvalues of A in Re s < 0.
    kyp_pr, kyp_spr     : verdicts of the Hamiltonian-pencil (KYP) test.
    sweep_pr, sweep_spr : verdicts of the frequency sweep.
    agree         : the two tests give the same pair of verdicts.
    feedthrough   : smallest eigenvalue of D + D^T (the value of Phi at w = oo).
    limit         : smallest eigenvalue of L = lim w^2 Phi on ker(D + D^T) (module docstring,
                    condition iii); -inf when w^2 Phi diverges there, None when D + D^T > 0.
    crossings     : rad/s where det Phi(w) = 0 (to tol): the pencil's imaginary-axis
                    eigenvalues, touch points or sign changes; () when there are none.
    poles         : eigenvalues of A.
    lmi_pr        : control.ispassive's answer when asked for (lmi=True), else None.
    reason        : one sentence: the first condition that fails, or why the verdict holds.
    """

    is_pr: bool
    is_spr: bool
    margin: float
    w_min: float
    hurwitz: bool
    kyp_pr: bool
    kyp_spr: bool
    sweep_pr: bool
    sweep_spr: bool
    agree: bool
    feedthrough: float
    limit: float | None
    crossings: tuple[float, ...]
    poles: tuple[complex, ...]
    lmi_pr: bool | None
    reason: str




# ---------------------------------------------------------------------------------------------
# the test


def positive_real(sys, *, tol=1e-8, points_per_decade=100, lmi=False):
    """Test whether a square Z(s) is positive real and strictly positive real (paper eq. 26).

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or (A, B, C, D) tuple
        Z(s) = D + C (sI - A)^-1 B, A : (n, n), B : (n, m), C : (m, n), D : (m, m). Must be
        continuous-time, proper and square (ValueError otherwise, with the reason).
    tol : float
        Relative tolerance of the sign decisions, in units of max_w ||Phi_n(w)||.
    points_per_decade : int
        Density of the logarithmic frequency sweep.
    lmi : bool
        Also ask control.ispassive (needs cvxopt; ImportError without it) and record it in lmi_pr.

    Returns
    -------
    PositiveRealResult
    """
    import scipy.linalg  # imported on use: scipy costs a second at start-up
    import control  # python-control: over a second to import, needed here only
    A, B, C, D = as_abcd(sys)
    n = A.shape[0]
    lmi_pr = _ispassive(A, B, C, D) if lmi else None

    # Balance A (a similarity, so Z is unchanged): it keeps the eigenvalue tolerances meaningful
    # for badly scaled realizations such as PID loops with N^2 ~ 1e6 entries.
    if n:
        A, T = scipy.linalg.matrix_balance(A, permute=False, separate=False)
        B, C = np.linalg.solve(T, B), C @ T
    normA = np.abs(A).max() if n else 0.0
    axis_tol = _AXIS_TOL * max(1.0, normA)
    poles = np.linalg.eigvals(A) if n else np.zeros(0, complex)
    on_axis = np.abs(poles.real) <= axis_tol
    hurwitz = bool(np.all(poles.real < -axis_tol))
    unstable = bool(np.any(poles.real > axis_tol))

    # Pole conditions (shared by both tests). The imaginary-axis part of Z is lossless when its
    # residues are Hermitian: it adds nothing to Phi, so Phi is that of the off-axis part.
    poles_ok, pole_reason, w_bad = True, "", None
    A0, B0, C0 = A, B, C
    if unstable:
        poles_ok = False
        worst = poles[np.argmax(poles.real)]
        pole_reason = f"A has an eigenvalue in the open right half plane ({worst:.6g})"
    if np.any(on_axis):
        (A0, B0, C0), (A2, B2, C2) = split_off_axis(A, B, C, axis_tol)
        ok, why, w_bad = axis_residues(A2, B2, C2)
        if not ok and poles_ok:
            poles_ok, pole_reason = False, why
    R = D + D.T
    feedthrough = float(np.linalg.eigvalsh(R).min())
    U1, R1, U2 = null_split(R)
    limit = limit_at_infinity(A, B, C, U1, R1, U2)

    # Frequency scale and the congruence Phi_n = T Phi T (module docstring).
    mods = np.abs(np.linalg.eigvals(A0)) if A0.shape[0] else np.zeros(0)
    mods = mods[mods > axis_tol]
    wc = float(mods.max()) if mods.size else 1.0
    wlo = float(mods.min()) if mods.size else 1.0
    P2 = U2 @ U2.T
    P1 = U1 @ U1.T

    def lam_min(w, normalized=True):
        w = np.atleast_1d(np.asarray(w, dtype=float))
        Phi = phi(A0, B0, C0, D, w)
        if normalized and U2.shape[1]:
            t = np.sqrt(1.0 + (w / wc) ** 2)[:, None, None]
            Tw = P1 + t * P2
            Phi = Tw @ Phi @ Tw
        lam = np.linalg.eigvalsh(Phi)
        return lam[:, 0], np.abs(lam).max(axis=1), np.abs(lam).min(axis=1)

    # 1. KYP / Hamiltonian pencil: candidate frequencies, between them and beyond.
    eigs = pencil_eigs(A0, B0, C0, R, wc)
    singular_pencil = eigs is None
    if singular_pencil:
        eigs = np.zeros(0, complex)
    # Candidates far above the fastest pole are numerical infinities of the pencil; there Phi
    # follows its asymptote, which condition (iii) settles.
    wk = np.unique(np.abs(eigs.imag[np.abs(eigs) <= 1e6 * wc]))
    # 0, the candidates, the midpoints between them (and between 0 and the first), and one point
    # beyond the last: one test point in every interval where the inertia of Phi is constant.
    edges = np.concatenate([[0.0], wk])
    beyond = 2.0 * edges[-1] + wc
    grid_k = np.concatenate([edges, (edges[:-1] + edges[1:]) / 2, [beyond]])
    lam_k, size_k, zero_k = lam_min(grid_k)

    # 2. Sweep: w = 0 and a log grid.
    lo = np.log10(wlo) - _DECADES
    hi = np.log10(wc) + _DECADES
    n_grid = int(np.ceil((hi - lo) * points_per_decade)) + 1
    grid_s = np.concatenate([[0.0], np.logspace(lo, hi, n_grid)])
    lam_s, size_s, _ = lam_min(grid_s)

    scale = max(size_k.max(), size_s.max())
    thr = tol * scale
    # The candidates where Phi is singular (to tol) are the true crossings / touch points.
    crossings = merge(edges[zero_k[: edges.size] <= thr], wc)
    limit_ok = True
    if limit is not None:
        # Phi_n -> L / wc^2 on ker R: compare in the same units as the sweep.
        limit_ok = bool(limit / wc**2 > thr)
    kyp_phi_pr = bool(lam_k.min() >= -thr)
    kyp_phi_pd = bool(lam_k.min() > thr) and not singular_pencil
    sweep_phi_pr = bool(lam_s.min() >= -thr)
    sweep_phi_pd = bool(lam_s.min() > thr)

    poles_ok = bool(poles_ok)
    kyp_pr = poles_ok and kyp_phi_pr
    sweep_pr = poles_ok and sweep_phi_pr
    kyp_spr = kyp_pr and hurwitz and kyp_phi_pd and limit_ok
    sweep_spr = sweep_pr and hurwitz and sweep_phi_pd and limit_ok
    agree = (kyp_pr, kyp_spr) == (sweep_pr, sweep_spr)

    margin, w_min = phi_margin(lambda w: lam_min(w, normalized=False)[0], grid_s, grid_k, feedthrough)
    if w_bad is not None:
        # A non-Hermitian residue K at jw0 adds (K - K^H) / (j (w - w0)) to Phi: unbounded,
        # both signs.
        margin, w_min = -np.inf, w_bad

    is_pr = kyp_pr and sweep_pr
    is_spr = kyp_spr and sweep_spr
    reason = _reason(
        is_pr=is_pr, is_spr=is_spr, agree=agree, poles_ok=poles_ok, pole_reason=pole_reason,
        hurwitz=hurwitz, margin=margin, w_min=w_min, thr=thr, limit=limit, limit_ok=limit_ok,
        feedthrough=feedthrough, singular_pencil=singular_pencil, lam_k=lam_k, grid_k=grid_k,
        lam_s=lam_s, grid_s=grid_s, kyp=(kyp_pr, kyp_spr), sweep=(sweep_pr, sweep_spr),
    )
    return PositiveRealResult(
        is_pr=is_pr, is_spr=is_spr, margin=margin, w_min=w_min, hurwitz=hurwitz,
        kyp_pr=kyp_pr, kyp_spr=kyp_spr, sweep_pr=sweep_pr, sweep_spr=sweep_spr, agree=agree,
        feedthrough=feedthrough, limit=limit, crossings=crossings,
        poles=tuple(complex(p) for p in poles), lmi_pr=lmi_pr, reason=reason,
    )


def _reason(*, is_pr, is_spr, agree, poles_ok, pole_reason, hurwitz, margin, w_min, thr, limit,
            limit_ok, feedthrough, singular_pencil, lam_k, grid_k, lam_s, grid_s, kyp, sweep):
    """One sentence explaining the verdict (the first failing condition, in definition order)."""
    note = "" if agree else (
        f" The Hamiltonian test (PR, SPR) = {kyp} and the sweep {sweep} disagree: "
        f"a borderline case, the verdict keeps only what both find."
    )
    if not poles_ok:
        return pole_reason + "." + note
    lam = np.concatenate([lam_k, lam_s])
    ws = np.concatenate([grid_k, grid_s])
    if not is_pr:
        return (f"Z(jw) + Z(jw)^H is indefinite: smallest eigenvalue {margin:.6g} at "
                f"w = {w_min:.6g} rad/s." + note)
    if is_spr:
        at_inf = (f"D + D^T > 0 (smallest eigenvalue {feedthrough:.6g})" if limit is None
                  else f"lim w^2 (Z + Z^H) on ker(D + D^T) > 0 (smallest eigenvalue {limit:.6g})")
        return ("SPR: A Hurwitz, Z(jw) + Z(jw)^H > 0 for all w, and " + at_inf + "." + note)
    # PR but not SPR: say why.
    if not hurwitz:
        return "PR but not SPR: Z has poles on the imaginary axis (A is not Hurwitz)." + note
    if singular_pencil:
        return ("PR but not SPR: det(Z(jw) + Z(jw)^H) = 0 at every w (Z + Z^~ is rank deficient)."
                + note)
    if lam.min() <= thr:
        j = int(np.argmin(lam))
        return (f"PR but not SPR: Z(jw) + Z(jw)^H is singular at w = {ws[j]:.6g} rad/s "
                f"(smallest eigenvalue {lam[j]:.3g})." + note)
    if not limit_ok:
        how = "diverges (Z(jw) + Z(jw)^H is indefinite as w -> oo)" if limit == -np.inf else (
            f"is not positive definite (smallest eigenvalue {limit:.6g}; relative degree > 1 "
            f"in some direction)")
        return f"PR but not SPR: lim w^2 (Z + Z^H) on ker(D + D^T) {how}." + note
    return "PR but not SPR." + note


def _ispassive(A, B, C, D):
    """control.ispassive's verdict (cvxopt required: raise ImportError with the reason)."""
    import control  # python-control: over a second to import, needed here only
    try:
        import cvxopt  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "lmi=True needs cvxopt for control.ispassive; rrarm does not require it"
        ) from exc
    return bool(control.ispassive(control.ss(A, B, C, D)))
