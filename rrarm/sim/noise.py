"""Seeded sensor noise of a sampled-data run (docs/sampled.md, "Noise"): a counter-based generator,
so that any stretch of the sequence is computed on its own, in any order, by NumPy here or by a few
lines of C (an exported controller's harness reproduces a noisy run exactly).

The unit normal of period k and channel c (C channels: q1..qn then qd1..qdn) is draw i = k C + c:

    x(j) = mix(seed + (j + 1) * GAMMA)        mod 2^64: the j-th output of splitmix64 seeded with seed
    mix(z): z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9;  z = (z ^ (z >> 27)) * 0x94D049BB133111EB;  z ^ (z >> 31)
    u1 = ((x(2 i) >> 11) + 0.5) 2^-53  in (0, 1),     u2 = (x(2 i + 1) >> 11) 2^-53  in [0, 1)
    g  = sqrt(-2 ln u1) cos(2 pi u2)                                          (Box-Muller)

GAMMA = 0x9E3779B97F4A7C15 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
generators").  All integer arithmetic is on unsigned 64-bit words and wraps.
"""
from __future__ import annotations

import numpy as np

GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_TWO_53 = float(2.0 ** -53)


def mix(z: np.ndarray) -> np.ndarray:
    """splitmix64's output function on an array of uint64 (wrapping arithmetic)."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def normals(seed: int, first_period: int, periods: int, channels: int) -> np.ndarray:
    """(periods, channels) unit normals of the periods first_period .. first_period + periods - 1,
    C-contiguous (CasADi's column-major (channels, periods))."""
    i = (np.arange(periods, dtype=np.uint64)[:, None] + np.uint64(first_period)) * np.uint64(channels) \
        + np.arange(channels, dtype=np.uint64)[None, :]
    j = np.uint64(2) * i
    key = np.uint64(seed)
    x1 = mix(key + (j + np.uint64(1)) * GAMMA)
    x2 = mix(key + (j + np.uint64(2)) * GAMMA)
    u1 = ((x1 >> np.uint64(11)).astype(np.float64) + 0.5) * _TWO_53
    u2 = (x2 >> np.uint64(11)).astype(np.float64) * _TWO_53
    return np.ascontiguousarray(np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2))
