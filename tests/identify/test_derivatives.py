"""Zero-phase filtered differentiation (rrarm.identify.derivatives) against the exact derivatives
of a Fourier trajectory, and identification from positions and torques alone (MuJoCo's PUMA)."""
from __future__ import annotations

import numpy as np
import pytest

from rrarm.identify import Measurements, identify
from rrarm.identify.derivatives import complete, savgol_window
from rrarm.identify.regressor import Layout
from tests.identify.conftest import fourier

TRIM = 75        # samples at each end: what complete() leaves out at 8 Hz, 200 Hz


@pytest.mark.parametrize("method", ["butterworth", "savgol"])
def test_derivatives_of_a_fourier_trajectory(method):
    t, q, qd, qdd = fourier(3, 4, 5.0, 4, 0.005, 2, 0.5)
    got = complete(Measurements(t, q, np.zeros_like(q)), method, cutoff_hz=8.0)
    inner = slice(TRIM, -TRIM)
    np.testing.assert_array_equal(got.t, t[inner])
    assert np.abs(got.qd - qd[inner]).max() <= 2e-3 * np.abs(qd).max()
    assert np.abs(got.qdd - qdd[inner]).max() <= 2e-2 * np.abs(qdd).max()
    # broken variant: a cut-off below the trajectory's harmonics (0.8 Hz) loses them
    low = complete(Measurements(t, q, np.zeros_like(q)), method, cutoff_hz=0.3)
    at = np.searchsorted(t, low.t)
    assert np.abs(low.qd - qd[at]).max() > 0.1 * np.abs(qd).max()


def test_savgol_window_follows_the_cutoff():
    fs = 200.0
    assert savgol_window(2.0, fs) > savgol_window(10.0, fs) > 0
    assert savgol_window(10.0, fs) % 2 == 1


def test_given_velocities_are_kept_and_differentiated():
    t, q, qd, qdd = fourier(2, 5, 5.0, 3, 0.005, 1, 0.5)
    got = complete(Measurements(t, q, np.zeros_like(q), qd=qd), "butterworth", cutoff_hz=8.0)
    assert np.abs(got.qdd - qdd[TRIM:-TRIM]).max() <= 1e-2 * np.abs(qdd).max()


def test_identification_from_positions_only(puma):
    """MuJoCo's torques along a trajectory given by q alone (200 Hz): velocities and accelerations
    by the Butterworth filter, torques filtered alike; the base parameters within 1e-3 of the largest."""
    t, q, qd, qdd, tau = puma.data(seed=5, dt=0.005, periods=2)
    result = identify(puma.robot, Measurements(t, q, tau), "butterworth", 8.0)
    true = Layout(puma.robot).true_values(puma.robot)
    assert np.abs(result.ols.x - true).max() <= 1e-3 * np.abs(true).max()
