"""Planar robots: the planar analogue of the pseudo-inertia (m >= 0 and I = Izz - mx^2 / m >= 0),
the paper's theta of rr (its base map read off the generated theta_b), and the SCS fallback.  The
torques are the robot's own here (what is tested is the parametrisation, not the dynamics, which
tests/numeric checks against SymPy and Pinocchio)."""
from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.identify import Measurements, identify
from rrarm.identify import consistent
from rrarm.identify.standard import of_parameters, smallest_eigenvalues
from tests.identify.conftest import fourier


def data(robot, seed=0, noise=0.0):
    t, q, qd, qdd = fourier(robot.n, seed, 5.0, 4, 0.01, 2, 0.8)
    tau = robot.inverse_dynamics_batch(q, qd, qdd)
    tau = tau + noise * np.random.default_rng(seed).normal(size=tau.shape)
    return Measurements(t, q, tau, qd, qdd)


@pytest.mark.parametrize("m, lc, inertia, physical", [(2.0, 0.3, 0.05, True), (2.0, 0.3, 0.0, True),
                                                      (2.0, 0.3, -0.01, False), (1e-3, 0.3, 0.05, True)])
def test_planar_analogue_is_the_inertia_about_the_centre_of_mass(m, lc, inertia, physical):
    robot = rrarm.Robot.load("rr_standard")
    params = {**robot.parameters, "m1": m, "lc1": lc, "I1": inertia}
    eig = smallest_eigenvalues(robot, of_parameters(robot, params))[0]
    assert (eig >= -1e-15) == physical


def test_paper_theta_of_rr():
    truth = rrarm.Robot.load("rr", m2=3.5, lc2=0.3, I2=0.07, d1=0.2, d2=0.1)
    result = identify("rr", data(truth))
    true_b = np.append(truth.theta_b, [0.2, 0.1])
    assert np.abs(result.ols.x - true_b).max() <= 1e-9 * np.abs(true_b).max()
    assert np.abs(result.consistent.x - true_b).max() <= 1e-7 * np.abs(true_b).max()
    # the physical parameters written back give the same base parameters in the paper's theta
    np.testing.assert_allclose(result.identified.theta_b, truth.theta_b, rtol=1e-7)
    assert result.identified.theta.shape == (9,)


def test_scs_when_clarabel_is_not_there(monkeypatch):
    truth = rrarm.Robot.load("rr_standard", m2=3.0, d1=0.3)
    monkeypatch.setattr(consistent, "SOLVERS", ("NO_SUCH_SOLVER", "SCS"))
    result = identify("rr_standard", data(truth, noise=0.01))
    assert result.consistent.solver == "SCS"
    assert result.consistent.min_eigenvalues.min() >= 0 and result.consistent.d.min() >= -1e-9
    assert np.abs(result.consistent.x - result.wls.x).max() <= 1e-3 * np.abs(result.wls.x).max()


def test_no_solver_is_one_error(monkeypatch):
    monkeypatch.setattr(consistent, "SOLVERS", ("NO_SUCH_SOLVER",))
    with pytest.raises(consistent.SolverError, match="NO_SUCH_SOLVER: not installed"):
        identify("rr_standard", data(rrarm.Robot.load("rr_standard")))
