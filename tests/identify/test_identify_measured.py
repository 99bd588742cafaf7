"""Identification from torques MuJoCo measured (tests/identify/mujoco_models.py) on the panda (7
joints) and the PUMA 560 (6): noise-free, the base parameters and friction come back to solver
precision; with noise, the validation error on a second trajectory is the noise level; the
consistent estimate is always physical (checked by the classical conditions here: m > 0, the
inertia about the centre of mass positive semi-definite with the triangle inequality), and on
short noisy data the OLS estimate is not."""
from __future__ import annotations

import numpy as np
import pytest

from rrarm.identify import Measurements, identify
from rrarm.identify.regressor import Layout

NOISE_FREE_OLS = 1e-9        # relative to the largest parameter (measured 2e-15)
NOISE_FREE_SDP = 1e-7        # measured 4e-10


def physical_by_classical_conditions(robot, pi, d, tol=1e-12):
    """m > 0, I_C = I_O - m (|c|^2 E - c c^T) with eigenvalues e1 <= e2 <= e3 >= -tol and
    e1 + e2 >= e3 - tol, d >= 0: a rigid body (written without the pseudo-inertia)."""
    for i in range(robot.n):
        m, h, six = pi[10 * i], pi[10 * i + 1:10 * i + 4], pi[10 * i + 4:10 * i + 10]
        I_O = np.array([[six[0], six[1], six[2]], [six[1], six[3], six[4]], [six[2], six[4], six[5]]])
        if not m > 0:
            return False
        c = h / m
        e = np.linalg.eigvalsh(I_O - m * (c @ c * np.eye(3) - np.outer(c, c)))
        if e[0] < -tol or e[0] + e[1] < e[2] - tol:
            return False
    return bool(np.all(d >= -tol))


@pytest.fixture(scope="module")
def noise_free(arm):
    t, q, qd, qdd, tau = arm.data(seed=1, periods=2)
    return identify(arm.robot, Measurements(t, q, tau, qd, qdd)), arm


def test_noise_free_recovers_the_base_parameters(noise_free):
    result, arm = noise_free
    true = Layout(arm.robot).true_values(arm.robot)
    scale = np.abs(true).max()
    assert np.abs(result.ols.x - true).max() <= NOISE_FREE_OLS * scale
    assert np.abs(result.wls.x - true).max() <= NOISE_FREE_OLS * scale
    assert np.abs(result.consistent.x - true).max() <= NOISE_FREE_SDP * scale
    assert result.ols.condition > 1 and np.isfinite(result.ols.condition)


def test_noise_free_predicts_mujoco_on_another_trajectory(noise_free):
    result, arm = noise_free
    t, q, qd, qdd, tau = arm.data(seed=7, harmonics=3, amplitude=0.6)
    predicted = result.predict(Measurements(t, q, tau, qd, qdd))
    assert np.abs(predicted - tau).max() <= 1e-7 * np.abs(tau).max()
    # the identified robot (physical parameters written back) predicts the same torques
    derived = result.identified.inverse_dynamics_batch(q, qd, qdd)
    assert np.abs(derived - tau).max() <= 1e-7 * np.abs(tau).max()


def test_noise_free_consistent_estimate_is_physical(noise_free):
    result, arm = noise_free
    assert physical_by_classical_conditions(arm.robot, result.consistent.pi, result.consistent.d)


def _noisy(arm, seed, rel, sigma=None, **kw):
    """Measurements with Gaussian torque noise: sigma per joint (default rel x the RMS torque + 1e-3)."""
    t, q, qd, qdd, tau = arm.data(seed=seed, **kw)
    rng = np.random.default_rng(100 + seed)
    if sigma is None:
        sigma = rel * np.sqrt(np.mean(tau ** 2, axis=0)) + 1e-3
    return Measurements(t, q, tau + sigma * rng.normal(size=tau.shape), qd, qdd), sigma


def test_with_noise_the_validation_error_is_the_noise_level(arm):
    meas, sigma = _noisy(arm, 2, 0.02, periods=3)
    result = identify(arm.robot, meas)
    val, _ = _noisy(arm, 9, 0.0, sigma=sigma, periods=1)
    rms = np.sqrt(np.mean((val.tau - result.predict(val)) ** 2, axis=0))
    assert np.all(rms <= 1.2 * sigma), rms / sigma
    assert np.all(rms >= 0.8 * sigma), rms / sigma      # the noise is there: not compared with itself
    assert physical_by_classical_conditions(arm.robot, result.consistent.pi, result.consistent.d)


def test_short_noisy_data_ols_is_not_physical_and_the_sdp_is(puma):
    """The PUMA's wrist links are light: one period of 5 % noise leaves OLS's standard parameters
    (the base estimate filled with the description along the unidentifiable directions)
    with a pseudo-inertia that is not positive semi-definite; the SDP's are physical."""
    meas, _ = _noisy(puma, 0, 0.05, dt=0.02, amplitude=0.5)
    result = identify(puma.robot, meas)
    assert not result.ols_physical()
    assert not physical_by_classical_conditions(puma.robot, result.ols_standard,
                                                np.maximum(result.ols.x[-6:], 0.0))
    assert physical_by_classical_conditions(puma.robot, result.consistent.pi, result.consistent.d)
    assert result.consistent.min_eigenvalues.min() > 0


def test_the_classical_check_rejects_a_broken_body(puma):
    """Broken variant: a link whose inertia breaks the triangle inequality fails the check."""
    from rrarm.identify.standard import of_parameters
    params = dict(puma.robot.parameters)
    params.update({"Ixx3": 0.001, "Iyy3": 0.001, "Izz3": 0.5})
    pi = of_parameters(puma.robot, params)
    assert not physical_by_classical_conditions(puma.robot, pi, np.zeros(6))


def test_standard_errors_against_numpy_least_squares(puma):
    """OLS on the stacked regressor (built here, solved by numpy.linalg.lstsq) and sigma^2 (W^T W)^-1."""
    meas, _ = _noisy(puma, 4, 0.02, dt=0.05)
    result = identify(puma.robot, meas)
    layout = result.layout
    W = layout.rows(meas.q, meas.qd, meas.qdd).reshape(-1, layout.size)
    y = meas.tau.reshape(-1)
    x, *_ = np.linalg.lstsq(W, y, rcond=None)
    r = y - W @ x
    sigma2 = r @ r / (W.shape[0] - W.shape[1])
    std = np.sqrt(np.diag(sigma2 * np.linalg.inv(W.T @ W)))
    np.testing.assert_allclose(result.ols.x, x, rtol=1e-8, atol=1e-10 * np.abs(x).max())
    np.testing.assert_allclose(result.ols.std, std, rtol=1e-6)
    sv = np.linalg.svd(W, compute_uv=False)
    assert result.ols.condition == pytest.approx(sv[0] / sv[-1], rel=1e-8)
