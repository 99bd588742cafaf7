"""A sampled-data stepper in plain Python/NumPy, written from docs/sampled.md and independent of
rrarm's CasADi code: its own splitmix64 + Box-Muller noise (Python integers), encoder
quantisation, a delay line of measurements, the zero-order hold with saturation, classical RK4 of
the plant with the torque held, and the controllers' discrete update typed out per law (explicit
Euler for the adaptation and integrator states, the trapezoidal rule for the reference model's
2 x 2 block per joint and for each PID derivative filter).  The laws and plants are the NumPy ones
of tests/scenarios/test_reference_stepper.py.
"""
from __future__ import annotations

import math

import numpy as np

from tests.scenarios.test_reference_stepper import NpModelReference, NpPID, NpSum

MASK = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15


def mix(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def normal(seed: int, i: int) -> float:
    """Unit normal number i: Box-Muller on the splitmix64 outputs 2 i and 2 i + 1 of the seed."""
    x1, x2 = mix((seed + (2 * i + 1) * GAMMA) & MASK), mix((seed + (2 * i + 2) * GAMMA) & MASK)
    u1, u2 = ((x1 >> 11) + 0.5) * 2.0**-53, (x2 >> 11) * 2.0**-53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def np_step(law, T, t, q, qd, xc, ref):
    """(tau, xc_next) of one control period of the NumPy law (docs/sampled.md, the discrete scheme)."""
    if isinstance(law, NpModelReference):
        des = law.desired(xc, ref)
        tau, inner_next = np_step(law.inner, T, t, q, qd, xc[4:], {**ref, **des})
        A = np.array([[0.0, 1.0], [-law.a_m0, -law.a_m1]])
        xm = xc[:4].copy()
        for j in range(2):                       # joint j's block (y_j, yd_j), r_j held
            x = np.array([xc[j], xc[2 + j]])
            dx = np.linalg.solve(np.eye(2) - T / 2 * A, T * (A @ x + np.array([0.0, law.b_m * ref["r"][j]])))
            xm[j], xm[2 + j] = x + dx
        return tau, np.concatenate([xm, inner_next])
    if isinstance(law, NpSum):
        tau, nexts, k = np.zeros(len(q)), [], 0
        for part in law.parts:
            tau_p, next_p = np_step(part, T, t, q, qd, xc[k:k + part.n], ref)
            tau, k = tau + tau_p, k + part.n
            nexts.append(next_p)
        return tau, np.concatenate(nexts)
    tau, dot = law.law(t, q, qd, xc, ref)
    nxt = xc + T * np.asarray(dot, float)
    if isinstance(law, NpPID):                   # filter states z_f' = N (x - z_f): the trapezoidal rule
        for k, name in enumerate(law.order):
            N = law.blocks[name].N
            nxt[2 * k + 1] = xc[2 * k + 1] + T * dot[2 * k + 1] / (1 + T * N / 2)
    return tau, nxt


def np_sampled(plant, law, reference, xc0, t_final, dt, output_dt, rate, delay=0, noise_q=None, noise_qd=None,
               resolution=None, saturation=None, seed=0, law_step=np_step):
    """The run at the stored samples: t, X (plant and controller states), tau (held on [t, t + T)),
    Y (what the controller read at t)."""
    n = 2
    m, per_sample = round(1.0 / rate / dt), round(output_dt * rate)
    T = m * dt
    periods = round(t_final * rate)
    sq = np.zeros(n) if noise_q is None else np.broadcast_to(np.asarray(noise_q, float), (n,))
    sqd = np.zeros(n) if noise_qd is None else np.broadcast_to(np.asarray(noise_qd, float), (n,))
    noisy = noise_q is not None or noise_qd is not None

    def measure(x, k):
        q, qd = x[:n].copy(), x[n:2 * n].copy()
        if noisy:
            q = q + sq * np.array([normal(seed, k * 2 * n + c) for c in range(n)])
            qd = qd + sqd * np.array([normal(seed, k * 2 * n + n + c) for c in range(n)])
        if resolution is not None:
            d = np.broadcast_to(np.asarray(resolution, float), (n,))
            q = np.floor(q / d + 0.5) * d
        return np.concatenate([q, qd])

    x, xc = plant.x0.copy(), np.asarray(xc0, float).copy()
    buffer = [measure(x, 0)] * (delay + 1)
    T_, X, TAU, Y = [], [], [], []
    h = dt
    for k in range(periods + 1):
        t = k * m * dt
        y = buffer[0]
        tau, xc_next = law_step(law, T, t, y[:n], y[n:], xc, reference(t))
        if saturation is not None:
            lim = np.broadcast_to(np.asarray(saturation, float), (n,))
            tau = np.minimum(np.maximum(tau, -lim), lim)
        if k % per_sample == 0:
            T_.append(t)
            X.append(np.concatenate([x, xc]))
            TAU.append(tau)
            Y.append(y)
        if k == periods:
            break
        for j in range(m):
            step = k * m + j
            k1 = plant.f(step, x, tau)
            k2 = plant.f(step, x + h / 2 * k1, tau)
            k3 = plant.f(step, x + h / 2 * k2, tau)
            k4 = plant.f(step, x + h * k3, tau)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xc = xc_next
        buffer = buffer[1:] + [measure(x, k + 1)]
    return np.array(T_), np.array(X), np.array(TAU), np.array(Y)
