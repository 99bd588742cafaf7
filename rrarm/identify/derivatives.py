"""Velocities and accelerations that the data does not give, by zero-phase filtered differentiation
(docs/identification.md "Derivatives"):

- butterworth (default): q (or the given qd) is low-pass filtered forwards and backwards
  (scipy.signal.butter of order ORDER at the cut-off frequency, sosfiltfilt: no phase lag, the
  magnitude response squared), then differentiated by central differences (np.gradient,
  second order);
- savgol: Savitzky-Golay derivatives (scipy.signal.savgol_filter, polynomial order POLYORDER) over
  a window of odd length 2 M + 1 samples, M chosen so that the smoothing filter's -3 dB frequency
  is about the cut-off: f_c ~ (POLYORDER + 1) / (3.2 M - 4.6) * f_s / 2 (Schafer, "What is a
  Savitzky-Golay filter?", IEEE Signal Processing Magazine 2011).

Both need uniform sampling (checked: every step within UNIFORM_TOL of the others').  The samples
within TRIM_PERIODS periods of the cut-off of either end are then left out: there the zero-phase
filter starts up from padding and the differences are one-sided (on MuJoCo's PUMA at 200 Hz, 8 Hz:
base parameters to 9e-2 with the ends, 4e-5 without).  When a
derivative is computed, the torques are filtered with the same filter (the regressor and the
torque then see the same filter: a torque left unfiltered would carry noise that the filtered
regressor cannot explain, and a filtered regressor lags an unfiltered torque in neither method).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import signal

from rrarm.identify.data import DataError, Measurements

ORDER = 4                     # Butterworth order
POLYORDER = 4                 # Savitzky-Golay polynomial order
DEFAULT_CUTOFF_HZ = 10.0      # the excitation of --design is below 1 Hz by default: well inside the pass band
UNIFORM_TOL = 1e-6            # relative spread of the sampling steps
TRIM_PERIODS = 3.0            # samples left out at each end: this many periods of the cut-off
METHODS = ("butterworth", "savgol")


def sampling_rate(meas: Measurements) -> float:
    """f_s [Hz] of uniformly sampled data; DataError naming the row where a step differs."""
    steps = np.diff(meas.t)
    if steps.size < 2:
        raise DataError(f"{meas.source}: column t: too few samples to differentiate")
    h = float(np.median(steps))
    off = np.flatnonzero(np.abs(steps - h) > UNIFORM_TOL * h)
    if off.size:
        row = int(off[0]) + 2
        raise DataError(f"{meas.source}: column t, row {row}: the sampling is not uniform (step "
                        f"{steps[off[0]]:.6g} s, the others {h:.6g} s), which filtered differentiation needs; "
                        "give the qd and qdd columns")
    return 1.0 / h


def savgol_window(cutoff_hz: float, fs: float) -> int:
    """The odd window length 2 M + 1 whose Savitzky-Golay smoothing cuts off near cutoff_hz."""
    fc = 2.0 * cutoff_hz / fs                     # relative to Nyquist
    M = max(math.ceil(((POLYORDER + 1) / fc + 4.6) / 3.2), POLYORDER // 2 + 1)
    return 2 * M + 1


def _check_cutoff(meas: Measurements, cutoff_hz: float, fs: float) -> None:
    if not (math.isfinite(cutoff_hz) and 0 < cutoff_hz < fs / 2):
        raise DataError(f"{meas.source}: --cutoff: must be between 0 and the Nyquist frequency "
                        f"{fs / 2:.6g} Hz of the data, got {cutoff_hz:g}")


class Differentiator:
    """filter(x) and derivative(x) along axis 0 of uniformly sampled columns."""

    def __init__(self, method: str, cutoff_hz: float, fs: float, n_samples: int, source: str):
        self.method, self.fs, self.h = method, fs, 1.0 / fs
        if method == "butterworth":
            self.sos = signal.butter(ORDER, cutoff_hz, fs=fs, output="sos")
            need = 3 * (2 * len(self.sos) + 1)     # sosfiltfilt's default padding
        else:
            self.window = savgol_window(cutoff_hz, fs)
            need = self.window
        if n_samples <= need:
            raise DataError(f"{source}: {n_samples} samples, too few for the {method} filter at "
                            f"{cutoff_hz:g} Hz (it needs more than {need}); raise --cutoff")

    def filter(self, x: np.ndarray) -> np.ndarray:
        if self.method == "butterworth":
            return signal.sosfiltfilt(self.sos, x, axis=0)
        return signal.savgol_filter(x, self.window, POLYORDER, axis=0)

    def derivative(self, x: np.ndarray, filtered: bool = False) -> np.ndarray:
        """d/dt of x; `filtered`: x has been through filter() already (butterworth only)."""
        if self.method == "butterworth":
            return np.gradient(x if filtered else self.filter(x), self.h, axis=0, edge_order=2)
        return signal.savgol_filter(x, self.window, POLYORDER, deriv=1, delta=self.h, axis=0)


def complete(meas: Measurements, method: str = "butterworth", cutoff_hz: float = DEFAULT_CUTOFF_HZ) -> Measurements:
    """The measurements with qd and qdd: given ones kept, missing ones by filtered differentiation
    (the torques filtered alike).  Unchanged when both are given."""
    if meas.qd is not None and meas.qdd is not None:
        return meas
    if method not in METHODS:
        raise DataError(f"{meas.source}: --derivatives: {method!r} is not one of {', '.join(METHODS)}")
    fs = sampling_rate(meas)
    _check_cutoff(meas, cutoff_hz, fs)
    diff = Differentiator(method, cutoff_hz, fs, len(meas), meas.source)
    if meas.qd is None:
        if method == "butterworth":
            qf = diff.filter(meas.q)
            qd = diff.derivative(qf, filtered=True)
            qdd = np.gradient(qd, diff.h, axis=0, edge_order=2)
        else:
            qd = diff.derivative(meas.q)
            qdd = signal.savgol_filter(meas.q, diff.window, POLYORDER, deriv=2, delta=diff.h, axis=0)
        q = diff.filter(meas.q)
    else:
        q, qd = diff.filter(meas.q), diff.filter(meas.qd)
        qdd = diff.derivative(meas.qd)
    done = dataclasses.replace(meas, q=q, qd=qd, qdd=qdd, tau=diff.filter(meas.tau))
    return trimmed(done, math.ceil(TRIM_PERIODS * fs / cutoff_hz - 1e-6))


def trimmed(meas: Measurements, samples: int) -> Measurements:
    """The measurements without `samples` at each end, where a zero-phase filter's start-up and
    the one-sided differences are least accurate."""
    if samples <= 0 or 2 * samples >= len(meas):
        return meas
    cut = slice(samples, len(meas) - samples)
    pick = (lambda x: None if x is None else x[cut])
    return dataclasses.replace(meas, t=meas.t[cut], q=meas.q[cut], tau=meas.tau[cut], qd=pick(meas.qd),
                               qdd=pick(meas.qdd))
