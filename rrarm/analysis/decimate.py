"""Min-max decimation of a time series for plotting: a 400 s run at output_dt = 0.01 s has 40 001
samples per line, some 30 times more than a figure has pixels across, and drawing them is most of
a figure's time.  Per bucket of consecutive samples the first and last sample and the minimum and
maximum are kept (in time order), so every extreme of the line -- a spike, a switch -- is drawn where
it is; with more buckets than the axes has pixels the drawn line is the same to the eye."""
from __future__ import annotations

import numpy as np

BUCKETS = 2000     # a figure's axes is 600-1400 px wide at dpi 120: >= 1.4 buckets a pixel


def envelope(t, y, buckets: int = BUCKETS):
    """(t, y) decimated to at most 4 samples a bucket; unchanged when short.  Non-finite samples
    are kept (a gap in the line stays a gap)."""
    t, y = np.asarray(t), np.asarray(y, float)
    n = len(t)
    if n <= 4 * buckets:
        return t, y
    size = -(-n // buckets)
    m = -(-n // size)
    starts = np.arange(m) * size
    padded = np.full(m * size, np.nan)
    padded[:n] = y
    block = padded.reshape(m, size)
    bad = ~np.isfinite(block)
    lo = np.argmin(np.where(bad, np.inf, block), axis=1)
    hi = np.argmax(np.where(bad, -np.inf, block), axis=1)
    keep = np.zeros(n, bool)
    keep[starts] = True
    keep[np.minimum(starts + size, n) - 1] = True
    keep[np.minimum(starts + lo, n - 1)] = True
    keep[np.minimum(starts + hi, n - 1)] = True
    keep[~np.isfinite(y)] = True
    return t[keep], y[keep]
