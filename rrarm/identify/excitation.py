"""Optimal excitation trajectories (docs/identification.md "Excitation design"): a finite Fourier
series per joint (Swevers, Ganseman, Tukel, De Schutter & Van Brussel, "Optimal robot excitation
and identification", IEEE T-RA 1997; rrarm.sim.references.Fourier)

    qd_i(t) = sum_{l=1..L} a_il cos(w l t) + b_il sin(w l t),   w = 2 pi / period,

whose coefficients minimise the condition number of the stacked regressor [Y_b | F] (the columns
that are identified, rrarm.identify.regressor) over SAMPLES points of one period, subject to

    q_min <= q_i(t) <= q_max,  |qd_i(t)| <= qd_max,  |qdd_i(t)| <= qdd_max

on a grid of GRID_PER_HARMONIC points per period of the highest harmonic, the limits shrunk by
MARGIN (a sinusoid sampled 20 times a period peaks at most 1 - cos(pi / 20) = 1.2 % above its
samples, so the limits hold between the points).  The trajectory starts at rest: a_i1 and b_i1
are eliminated by qd_i(0) = sum_l a_il = 0 and qdd_i(0) = w sum_l l b_il = 0, so a scenario
starts its plant at q(0) with no transient, and each joint swings about the middle of its range
(q0_i fixed there).  q, qd and qdd are linear in the coefficients: L-BFGS-B minimises log cond
plus a penalty on the grid's excess over the limits, with the cost's gradient from the extreme
singular vectors, and the result is scaled per joint into the limits exactly (they are
homogeneous in the joint's coefficients).

Limits: a robot derived from a URDF has its joints' lower/upper/velocity; accelerations, and
every limit of a planar or DH description (which state none), default to DEFAULT_LIMITS; each
may be overridden.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from rrarm.identify.regressor import Layout
from rrarm.identify.urdf import joint_limits
from rrarm.sim.references import Fourier

SAMPLES = 60                 # points of one period in the cost
GRID_PER_HARMONIC = 20       # constraint points per period of the highest harmonic
MARGIN = 0.02
PENALTY = 100.0
# rad, rad/s, rad/s^2 (m, m/s, m/s^2 for a prismatic joint)
DEFAULT_LIMITS = {"revolute": (-math.pi / 2, math.pi / 2, 1.5, 6.0), "prismatic": (-0.2, 0.2, 0.3, 2.0)}


@dataclass(frozen=True)
class Limits:
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    source: tuple                    # per joint: where the position and velocity limits come from

    def check(self) -> None:
        for name, ok in (("q_min < q_max", self.q_min < self.q_max), ("qd_max > 0", self.qd_max > 0),
                         ("qdd_max > 0", self.qdd_max > 0)):
            bad = np.flatnonzero(~ok)
            if bad.size:
                raise ValueError(f"joint {bad[0] + 1}: the limits need {name}")


def limits_of(robot, overrides: dict | None = None) -> Limits:
    """The robot's joint limits (module docstring); overrides: q_min, q_max, qd_max, qdd_max, each
    a scalar or n values."""
    n = robot.n
    q_min, q_max, qd_max, qdd_max = (np.array([DEFAULT_LIMITS[k][c] for k in robot.joint_types]) for c in range(4))
    source = ["default"] * n
    urdf = joint_limits(robot)
    if urdf is not None:
        for i, j in enumerate(urdf):
            if math.isfinite(j.lower) and math.isfinite(j.upper):
                q_min[i], q_max[i], source[i] = j.lower, j.upper, "urdf"
            if math.isfinite(j.velocity) and j.velocity > 0:
                qd_max[i] = j.velocity
    values = {"q_min": q_min, "q_max": q_max, "qd_max": qd_max, "qdd_max": qdd_max}
    for key, value in (overrides or {}).items():
        if value is None:
            continue
        v = np.broadcast_to(np.asarray(value, float), (n,)).copy() if np.size(value) in (1, n) else None
        if v is None:
            raise ValueError(f"--{key.replace('_', '-')}: one value or {n} (one per joint), got {np.size(value)}")
        values[key] = v
    out = Limits(**values, source=tuple(source))
    out.check()
    return out


@dataclass(frozen=True)
class Design:
    reference: Fourier
    condition: float                 # cond of the stacked regressor over one period, optimised
    condition_start: float           # at the (feasible, random) starting point
    limits: Limits
    iterations: int


class _Series:
    """q, qd, qdd at times t as linear maps of one joint's free coefficients c = (a_2..a_L, b_2..b_L)."""

    def __init__(self, t: np.ndarray, L: int, period: float):
        w = 2 * np.pi / period
        l = np.arange(1, L + 1)
        S, Cc = np.sin(np.outer(t, w * l)), np.cos(np.outer(t, w * l))
        # full coefficients (a_1..a_L, b_1..b_L) = E c, with a_1 = -sum a_l, b_1 = -sum l b_l / 1
        E = np.zeros((2 * L, 2 * (L - 1)))
        E[1:L, :L - 1] = np.eye(L - 1)
        E[0, :L - 1] = -1.0
        E[L + 1:, L - 1:] = np.eye(L - 1)
        E[L, L - 1:] = -l[1:]
        self.q = np.hstack([S / (w * l), -Cc / (w * l)]) @ E
        self.qd = np.hstack([Cc, S]) @ E
        self.qdd = np.hstack([-S * (w * l), Cc * (w * l)]) @ E
        self.E, self.L = E, L


def _unpack(x, n, L):
    k = 2 * (L - 1)
    return x[:n * k].reshape(n, k), x[n * k:]


def to_reference(x, n: int, L: int, period: float) -> Fourier:
    C, q0 = _unpack(x, n, L)
    s = _Series(np.zeros(1), L, period)
    full = C @ s.E.T                                   # (n, 2L)
    a, b = full[:, :L], full[:, L:]
    return Fourier(tuple(map(float, q0)), tuple(tuple(map(float, r)) for r in a),
                   tuple(tuple(map(float, r)) for r in b), float(period))


def design(robot, limits: Limits | None = None, harmonics: int = 5, period: float = 10.0, seed: int = 0,
           maxiter: int = 150) -> Design:
    """The excitation of minimal condition number within the limits (module docstring)."""
    from threadpoolctl import threadpool_limits
    # Thousands of SVDs of a few hundred rows: one BLAS thread each (a threaded OpenBLAS takes
    # 100x longer on such sizes when the cores are busy).
    with threadpool_limits(limits=1, user_api="blas"):
        return _design(robot, limits, harmonics, period, seed, maxiter)


def _design(robot, limits, harmonics, period, seed, maxiter) -> Design:
    if harmonics < 2:
        raise ValueError("--harmonics: at least 2 (the first is fixed by starting at rest)")
    limits = limits if limits is not None else limits_of(robot)
    n, L = robot.n, harmonics
    layout = Layout(robot)
    cost_t = np.arange(SAMPLES) * period / SAMPLES
    grid = np.arange(GRID_PER_HARMONIC * L) * period / (GRID_PER_HARMONIC * L)
    cs, gs = _Series(cost_t, L, period), _Series(grid, L, period)
    k = 2 * (L - 1)
    mid = 0.5 * (limits.q_min + limits.q_max)
    half = 0.5 * (limits.q_max - limits.q_min) * (1 - MARGIN)

    def states(x, s):
        C, q0 = _unpack(x, n, L)
        return (s.q @ C.T + q0, s.qd @ C.T, s.qdd @ C.T)

    def cost(x):
        return _log_condition(layout, states(x, cs))[0]

    def cost_and_gradient(x):
        """log cond and d log cond / dx: the singular vectors' first-order change, sum over the samples of
        u^T (dW/d state) v / s for the largest and smallest singular values; dW / d state of joint i's
        q, qd or qdd at every sample at once by a difference of one batch call (W is linear in qdd,
        and each sample's rows depend on its own state only)."""
        sig = states(x, cs)
        value, W, (u1, v1, s1), (un, vn, sn) = _log_condition(layout, sig, vectors=True)
        g = np.zeros_like(x)
        for which, S in enumerate((cs.q, cs.qd, cs.qdd)):
            scale = max(float(np.abs(sig[which]).max()), 1.0)
            h = 1e-6 * scale
            for i in range(n):
                moved = [a.copy() for a in sig]
                moved[which][:, i] += h
                dW = (layout.rows(*moved).reshape(-1, layout.size) - W) / h
                per_row = (u1 * (dW @ v1)) / s1 - (un * (dW @ vn)) / sn          # (samples * n,)
                per_sample = per_row.reshape(-1, n).sum(axis=1)                   # (samples,)
                g[i * k:(i + 1) * k] += per_sample @ S
                if which == 0:
                    g[n * k + i] += per_sample.sum()
        return value, g

    # The limits, per joint and signal: |M_s c_i| <= lim on the grid (q about its middle; the
    # offset is held there).  A penalty rho sum relu(|M c| / lim - 1)^2 keeps the search inside;
    # the result is then scaled per joint into the limits exactly (they are homogeneous in c_i).
    signals = ((gs.q, half), (gs.qd, limits.qd_max * (1 - MARGIN)), (gs.qdd, limits.qdd_max * (1 - MARGIN)))

    def penalty(x):
        C, _ = _unpack(x, n, L)
        value, grad = 0.0, np.zeros_like(C)
        for M, lim in signals:
            v = (M @ C.T) / lim                               # (grid, n)
            over = np.maximum(np.abs(v) - 1.0, 0.0)
            value += float((over ** 2).sum())
            grad += ((2 * over * np.sign(v)) / lim).T @ M
        return PENALTY * value, PENALTY * np.concatenate([grad.ravel(), np.zeros(n)])

    def into_limits(x):
        C, q0 = _unpack(x, n, L)
        peak = np.max([np.abs(M @ C.T).max(axis=0) / lim for M, lim in signals], axis=0)
        return np.concatenate([(C / np.maximum(peak, 1.0)[:, None]).ravel(), q0])

    def total(x):
        pv, pg = penalty(x)
        value, g = cost_and_gradient(x)
        return value + pv, g + pg

    rng = np.random.default_rng(seed)
    x0 = into_limits(np.concatenate([rng.normal(size=n * k) * 10.0, mid]))
    start = cost(x0)
    free = [(None, None)] * (n * k) + [(m, m) for m in mid]
    res = minimize(total, x0, jac=True, method="L-BFGS-B", bounds=free, options={"maxiter": maxiter})
    x = into_limits(res.x)
    if not cost(x) <= start:
        x = x0
    return Design(to_reference(x, n, L, period), float(np.exp(cost(x))), float(np.exp(start)), limits, int(res.nit))


def _log_condition(layout, sig, vectors: bool = False):
    """log cond of the stacked regressor at the states sig = (q, qd, qdd); with its singular vectors."""
    W = layout.rows(*sig).reshape(-1, layout.size)
    if not vectors:
        sv = np.linalg.svd(W, compute_uv=False)
        return (float(np.log(sv[0] / max(sv[-1], 1e-300))),)
    U, sv, Vt = np.linalg.svd(W, full_matrices=False)
    smin = max(sv[-1], 1e-300)
    return float(np.log(sv[0] / smin)), W, (U[:, 0], Vt[0], sv[0]), (U[:, -1], Vt[-1], smin)
