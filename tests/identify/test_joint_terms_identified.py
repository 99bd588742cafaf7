"""Identification of a robot with declared joint terms (planar3_geared): the torques are made
here with the exact dry friction Fc sign(qd) -- the form rrarm.identify.regressor.JOINT_TERMS fits --
from the robot's rigid and armature dynamics (inverse dynamics minus its smooth F), so the
noise-free OLS estimate gives back theta_b, d, Fc and the offsets, and the consistent estimate the
physical parameters; the smooth model fitted to the same data does not (the broken variant)."""
from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.identify import identify
from rrarm.identify.data import Measurements
from rrarm.identify.regressor import Layout


@pytest.fixture(scope="module")
def case():
    robot = rrarm.Robot.load("planar3_geared")
    t = np.arange(0.0, 20.0, 0.005)
    w = np.array([0.7, 1.1, 1.7])
    q = 0.8 * np.sin(np.outer(t, w)) + 0.3 * np.sin(np.outer(t, 2.3 * w))
    qd = 0.8 * w * np.cos(np.outer(t, w)) + 0.3 * 2.3 * w * np.cos(np.outer(t, 2.3 * w))
    qdd = -0.8 * w**2 * np.sin(np.outer(t, w)) - 0.3 * (2.3 * w) ** 2 * np.sin(np.outer(t, 2.3 * w))
    p = robot.parameters
    Fc = np.array([p[f"Fc{i}"] for i in range(1, 4)])
    tau = robot.inverse_dynamics_batch(q, qd, qdd) - robot.F_batch(qd) + Fc * np.sign(qd) + \
        np.array([p[f"offset{i}"] for i in range(1, 4)])
    return robot, Measurements(t, q, tau, qd, qdd)


def test_layout_has_the_declared_terms_in_sign_form(case):
    robot, meas = case
    layout = Layout(robot)
    assert [t.kind for t in layout.terms] == ["viscous", "coulomb", "offset"]
    assert layout.term_names[3:6] == ["Fc1", "Fc2", "Fc3"]
    W = layout.rows(meas.q[:5], meas.qd[:5], meas.qdd[:5])
    k = layout.n_base + 3
    np.testing.assert_array_equal(W[:, 0, k], np.sign(meas.qd[:5, 0]))
    assert [t.kind for t in Layout(rrarm.Robot.load("planar3")).terms] == ["viscous"]


def test_noise_free_identification_gives_the_joint_terms_back(case):
    robot, meas = case
    result = identify(robot, meas)
    true = result.layout.true_values(robot)
    assert np.abs(result.ols.x - true).max() < 1e-8 * np.abs(true).max()
    for name in ("Fc1", "Fc2", "Fc3", "offset1", "offset2", "d3", "Im2", "Im3"):
        assert result.parameters[name] == pytest.approx(robot.parameters[name], rel=1e-5, abs=1e-6), name


def test_the_smooth_form_does_not_fit_dry_friction_data(case):
    """Broken variant: the torques of the smooth tanh model differ from the dry-friction data at
    the velocity reversals, by up to Fc."""
    robot, meas = case
    smooth = robot.inverse_dynamics_batch(meas.q, meas.qd, meas.qdd)
    assert np.abs(smooth - meas.tau).max() > 0.1
