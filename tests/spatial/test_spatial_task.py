"""Operational-space control on the spatial elbow arm (derive/spatial/task.py, docs/spatial.md): the
task functions against the tip position and finite differences, det J against the textbook closed form
of an elbow arm, the singularity scale, the 3-D path check by inverse kinematics, the spatial circle,
the one-line refusals of mismatched references, and Vdot = -s^T K_D s along the true plant."""
from __future__ import annotations

import copy

import casadi as ca
import numpy as np
import pytest

import rrarm
from rrarm.control import OperationalSpace
from rrarm.model.workspace import check_task_path_of
from rrarm.scenario.schema import ScenarioError, parse_scenario
from rrarm.sim.references import Circle

A2, A3 = 0.5, 0.4           # robots/elbow3.yaml: the upper arm and the forearm


@pytest.fixture(scope="module")
def elbow3():
    return rrarm.Robot.load("elbow3")


def _q(rng):
    """A configuration away from the singular families (elbow stretched, tip on the waist's axis):
    |det J| >= 0.3 det_scale by the closed form below, outside the damping band w < w0 = 0.2."""
    while True:
        q = np.array([rng.uniform(-3, 3), rng.uniform(-0.8, 0.8), -rng.uniform(0.5, 2.5)])
        det = A2 * A3 * np.sin(q[2]) * (A2 * np.cos(q[1]) + A3 * np.cos(q[1] + q[2]))
        if abs(det) >= 0.3 * 0.139:
            return q


def test_task_functions_are_the_tip_and_its_derivatives(elbow3):
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        q, qd = _q(rng), rng.normal(size=3)
        np.testing.assert_allclose(elbow3.task_x(q), elbow3.fk(q), atol=1e-15)
        J_fd = np.column_stack([(elbow3.fk(q + h * e) - elbow3.fk(q - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(elbow3.task_J(q), J_fd, atol=1e-8)
        Jdot_fd = (elbow3.task_J(q + h * qd) - elbow3.task_J(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(elbow3.task_Jdot(q, qd), Jdot_fd, atol=1e-7)


def test_det_J_is_the_elbow_arms_closed_form_and_the_scale_its_maximum(elbow3):
    """det J = +-a2 a3 sin q3 (a2 cos q2 + a3 cos(q2 + q3)) (the elbow, and the tip's distance from the
    waist's axis); det_scale is its largest magnitude, max over q2 of that distance being
    sqrt(a2^2 + a3^2 + 2 a2 a3 cos q3)."""
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 3)
        closed = A2 * A3 * np.sin(q[2]) * (A2 * np.cos(q[1]) + A3 * np.cos(q[1] + q[2]))
        assert abs(np.linalg.det(elbow3.task_J(q))) == pytest.approx(abs(closed), abs=1e-14)
    q3 = np.linspace(0, np.pi, 200001)
    largest = A2 * A3 * np.max(np.sin(q3) * np.sqrt(A2**2 + A3**2 + 2 * A2 * A3 * np.cos(q3)))
    task = elbow3.manifest["task"]
    assert task["coordinates"] == ["x", "y", "z"] and task["workspace"] is None
    assert task["det_scale"] == pytest.approx(largest, rel=2e-3) and task["det_scale"] <= largest * (1 + 1e-6)


def test_spatial_circle_lies_in_its_plane():
    c = Circle((0.6, 0.0, 0.45), 0.15, 4.0, 0.3, "yz")
    for t in (0.0, 0.7, 2.9):
        sig = {k: np.array(v).ravel() for k, v in c.signals(ca.DM(t)).items()}
        e = sig["x_d"] - np.array([0.6, 0.0, 0.45])
        assert e[0] == 0 and np.hypot(e[1], e[2]) == pytest.approx(0.15)
        phi = 0.3 + 2 * np.pi * t / 4.0
        np.testing.assert_allclose(e[1:], 0.15 * np.array([np.cos(phi), np.sin(phi)]), atol=1e-15)
        h = 1e-5
        xp, xm = (np.array(c.signals(ca.DM(t + s))["x_d"]).ravel() for s in (h, -h))
        np.testing.assert_allclose(sig["xd_d"], (xp - xm) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(sig["xdd_d"], (xp - 2 * sig["x_d"] + xm) / h**2, atol=1e-4)
    with pytest.raises(ValueError, match="plane"):
        Circle((0.6, 0.0), 0.15, 4.0, 0.0, "xz")


def _path(center, radius, plane="yz", n=400):
    t = np.linspace(0, 4, n)
    u, v = (np.eye(3)[:, "xyz".index(a)] for a in plane)
    ph = 2 * np.pi * t / 4
    return t, np.array(center) + radius * (np.cos(ph)[:, None] * u + np.sin(ph)[:, None] * v)


def test_the_3d_path_check_by_inverse_kinematics(elbow3):
    task, q0 = elbow3.manifest["task"], np.array([0.24498, 0.77962, -1.63333])
    assert check_task_path_of(elbow3, task, *_path((0.6, 0.0, 0.45), 0.15), q0, 0.05, 0.2) is None
    far = check_task_path_of(elbow3, task, *_path((0.9, 0.0, 0.45), 0.5), q0, 0.05, 0.2)
    assert far.startswith("the desired task path is out of reach at t = ")     # |x| beyond a2 + a3 from the shoulder
    # a horizontal circle through the waist's axis (x = y = 0): det J = 0 there
    axis = check_task_path_of(elbow3, task, *_path((0.1, 0.0, 0.6), 0.1, "xy"), np.array([0.0, 0.3, -2.0]), 0.05, 0.2)
    assert "near a singular configuration" in axis and "< singularity.w0 = 0.2" in axis


SCENARIO = {"name": "t", "robot": "elbow3", "plant": {"type": "arm", "q0": [0.24498, 0.77962, -1.63333]},
            "reference": {"type": "circle", "center": [0.6, 0.0, 0.45], "radius": 0.15, "period": 4.0, "plane": "yz"},
            "controller": {"type": "opspace", "K_D": 100.0, "Gamma": 50.0}, "simulation": {"t_final": 4.0}}


def _refused(data) -> str:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return str(err.value)


def test_spatial_scenarios_are_checked_in_one_line():
    parse_scenario(SCENARIO)
    planar = copy.deepcopy(SCENARIO)
    planar["reference"] = {"type": "circle", "center": [0.6, 0.0], "radius": 0.15, "period": 4.0}
    msg = _refused(planar)
    assert "reference.center: robot elbow3's tip position is (x, y, z): 3 entries, got 2" in msg and "\n" not in msg
    phi = copy.deepcopy(SCENARIO)
    phi["controller"]["phi_d"] = 0.2
    assert "controller.phi_d: robot elbow3's task coordinates are x, y, z" in _refused(phi)
    plane = copy.deepcopy(planar)
    plane["reference"]["plane"] = "yz"
    assert "plane: a circle with a 2-entry center lies in the x-y plane" in _refused(plane)
    wall = {**SCENARIO, "plant": {"type": "arm_wall", "wall_x": 0.7, "k_e": 5000.0, "q0": SCENARIO["plant"]["q0"]},
            "reference": {"type": "force_profile", "y_d": 0.3},
            "controller": {"type": "force", "k_e": 5000.0, "wall_x": 0.7}}
    assert "controller.type: force (a wall in the x-y plane) is planar; robot elbow3's" in _refused(wall)
    far = copy.deepcopy(SCENARIO)
    far["reference"]["center"] = [0.9, 0.0, 0.45]
    assert "reference: the desired task path is out of reach" in _refused(far)


def test_opspace_Vdot_is_minus_s_KD_s_on_elbow3(elbow3):
    """Along the true plant (no friction): Vdot = s^T M_x sdot + 1/2 s^T Mdot_x s
    + theta_tilde^T Gamma^-1 theta_hat_dot = -s^T K_D s, M_x = J^-T H J^-1 (NumPy, finite-difference Mdot)."""
    robot = elbow3.with_parameters(d1=0.0, d2=0.0, d3=0.0)
    rng = np.random.default_rng(5)
    A = rng.normal(size=(3, 3))
    ctl = OperationalSpace(K_D=50 * np.eye(3) + A @ A.T, lam=np.diag(rng.uniform(5, 12, 3)),
                           Gamma=np.diag(rng.uniform(5, 50, 30)), theta_hat0=np.zeros(30), model=robot)
    theta, Gi = robot.theta, np.linalg.inv(ctl.Gamma)

    def Mx(q):
        Ji = np.linalg.inv(robot.task_J(q))
        return Ji.T @ robot.H(q) @ Ji

    for _ in range(10):
        q, qd = _q(rng), rng.normal(size=3)
        theta_hat = theta + rng.normal(0, 1, 30)
        x_d, xd_d, xdd_d = robot.task_x(q) + rng.normal(0, 0.05, 3), rng.normal(0, 0.5, 3), rng.normal(0, 2, 3)
        ref = {"x_d": ca.DM(x_d), "xd_d": ca.DM(xd_d), "xdd_d": ca.DM(xdd_d)}
        tau, theta_hat_dot = (np.array(v).ravel() for v in ctl.law(0.0, ca.DM(q), ca.DM(qd), ca.DM(theta_hat), ref))
        qdd = robot.forward_dynamics(q, qd, tau)
        J, Jdot = robot.task_J(q), robot.task_Jdot(q, qd)
        x_e, xd_e = robot.task_x(q) - x_d, J @ qd - xd_d
        s = xd_e + ctl.lam @ x_e
        sdot = J @ qdd + Jdot @ qd - (xdd_d - ctl.lam @ xd_e)
        h = 1e-6
        Mdot = (Mx(q + h * qd) - Mx(q - h * qd)) / (2 * h)
        Vdot = s @ Mx(q) @ sdot + 0.5 * s @ Mdot @ s + (theta_hat - theta) @ Gi @ theta_hat_dot
        expected = -s @ ctl.K_D @ s
        assert Vdot == pytest.approx(expected, rel=1e-6, abs=1e-7 * (1 + abs(expected)))
