"""Operational-space control of the tip pose on the PUMA 560 (rrarm.control.pose): the orientation
error against SciPy's quaternion of R R_d^T, its rate d e_o/dt = E omega by finite differences, and
along the true plant (no friction) Vdot = -s^T K_D s with V the joint-space function of s_q = J^-1 s
(finite differences of V in NumPy, independent of the law's algebra) and qrdd = d/dt qrd."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rrarm
from rrarm.control import OperationalSpace
from rrarm.control.pose import orientation_error, rotation_matrix, rotation_vector
from rrarm.scenario.schema import ScenarioError, parse_scenario

Q0 = np.array([-1.49865, 0.799, 0.40201, 1.29972, 1.29852, -0.20066])   # scenarios/opspace_puma560.yaml
R_D = (0.996, 1.4251, 0.4837)


@pytest.fixture(scope="module")
def puma():
    return rrarm.Robot.load("puma560")


def _e_o(R, R_d):
    """The vector part of the quaternion of R R_d^T with eta >= 0 (SciPy: x, y, z, w)."""
    quat = Rotation.from_matrix(R @ R_d.T).as_quat()
    return np.sign(quat[3]) * quat[:3]


def test_orientation_error_is_the_quaternion_vector_part():
    rng = np.random.default_rng(1)
    for angle in (0.0, 0.3, 2.0, 3.0, 3.5, 5.0):           # beyond pi the sign is fixed so that eta >= 0
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R_d = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        R = Rotation.from_rotvec(angle * axis).as_matrix() @ R_d
        e_o, eta = (np.array(v).ravel() for v in orientation_error(ca.DM(R), R_d))
        np.testing.assert_allclose(e_o, _e_o(R, R_d), atol=1e-12)
        assert eta[0] == pytest.approx(abs(np.cos(angle / 2)), abs=1e-12) and eta[0] >= 0
    r = np.array([0.3, -1.1, 0.7])
    np.testing.assert_allclose(rotation_matrix(r), Rotation.from_rotvec(r).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(rotation_vector(rotation_matrix(r)), r, atol=1e-12)


def _law(robot, rng):
    A = rng.normal(size=(6, 6))
    p = len(robot.theta_names)
    return OperationalSpace(K_D=np.diag([50.0, 50, 50, 2, 2, 2]) + 0.1 * A @ A.T, lam=np.diag(rng.uniform(5, 12, 6)),
                            Gamma=np.diag(rng.uniform(0.5, 5, p)), theta_hat0=np.zeros(p), model=robot,
                            orientation_d=R_D)


def _reference(t):
    """A tip path (p_d, v_d, a_d) near the PUMA's q0 (a circle of 0.1 m, 4 s)."""
    w = np.pi / 2
    c, s = np.cos(w * t), np.sin(w * t)
    p = np.array([0.1, -0.685, -0.134]) + 0.1 * np.array([c, 0.0, s])
    return p, 0.1 * w * np.array([-s, 0.0, c]), -0.1 * w**2 * np.array([c, 0.0, s])


def _sq(robot, ctl, q, qd, t):
    """s_q = qd - J^-1 xr in NumPy: xr = [v_d - lam_p e_p; -lam_o e_o] (lam a 6 x 6 gain on [e_p; e_o])."""
    T = robot.pose(q)
    p_d, v_d, _ = _reference(t)
    e = np.concatenate([T[:3, 3] - p_d, _e_o(T[:3, :3], rotation_matrix(R_D))])
    xr = np.concatenate([v_d, np.zeros(3)]) - ctl.lam @ e
    return qd - np.linalg.solve(robot.task_J(q), xr), np.linalg.solve(robot.task_J(q), xr)


def _ref_dm(t):
    p_d, v_d, a_d = _reference(t)
    return {"x_d": ca.DM(p_d), "xd_d": ca.DM(v_d), "xdd_d": ca.DM(a_d)}


def test_pose_law_Vdot_is_minus_s_KD_s_and_qrdd_is_the_derivative_of_qrd(puma):
    rng = np.random.default_rng(4)
    ctl = _law(puma, rng)
    theta, Gi = puma.theta, np.linalg.inv(ctl.Gamma)
    qv, qdv, thv, tv = ca.SX.sym("q", 6), ca.SX.sym("qd", 6), ca.SX.sym("th", len(theta)), ca.SX.sym("t")
    tau, th_dot = ctl.law(tv, qv, qdv, thv, {k: v for k, v in zip(("x_d", "xd_d", "xdd_d"), _sym_reference(tv))})
    ref = ctl.task_reference(dict(zip(("x_d", "xd_d", "xdd_d"), _sym_reference(tv))))
    _, _, aux = ctl.task_law(qv, qdv, thv, *ref)
    f = ca.Function("f", [tv, qv, qdv, thv], [tau, th_dot, aux["s"], aux["qrd"], aux["qrdd"]])

    def rhs(t, q, qd, th):
        tau, th_dot = (np.array(v).ravel() for v in f(t, q, qd, th)[:2])
        return qd, puma.forward_dynamics(q, qd, tau), th_dot

    def V(t, q, qd, th):
        s_q, _ = _sq(puma, ctl, q, qd, t)
        return 0.5 * s_q @ puma.H(q) @ s_q + 0.5 * (th - theta) @ Gi @ (th - theta)

    h = 1e-6
    for _ in range(6):
        t = rng.uniform(0, 4)
        q = Q0 + rng.normal(0, 0.05, 6)
        qd, th = rng.normal(0, 0.3, 6), theta + rng.normal(0, 0.2, len(theta))
        _, _, s, qrd, qrdd = (np.array(v).ravel() for v in f(t, q, qd, th))
        s_q, qrd_np = _sq(puma, ctl, q, qd, t)
        np.testing.assert_allclose(qrd, qrd_np, atol=1e-10)
        np.testing.assert_allclose(np.linalg.solve(puma.task_J(q), s), s_q, atol=1e-10)
        dq, dqd, dth = rhs(t, q, qd, th)
        plus, minus = (t + h, q + h * dq, qd + h * dqd, th + h * dth), (t - h, q - h * dq, qd - h * dqd, th - h * dth)
        Vdot = (V(*plus) - V(*minus)) / (2 * h)
        expected = -s @ ctl.K_D @ s
        assert Vdot == pytest.approx(expected, rel=1e-5, abs=1e-6 * (1 + abs(expected)))
        qrdd_fd = (_sq(puma, ctl, *plus[1:3], plus[0])[1] - _sq(puma, ctl, *minus[1:3], minus[0])[1]) / (2 * h)
        np.testing.assert_allclose(qrdd, qrdd_fd, rtol=1e-5, atol=1e-5 * (1 + np.abs(qrdd).max()))


def _sym_reference(t):
    w = np.pi / 2
    c, s = ca.cos(w * t), ca.sin(w * t)
    return (ca.DM([0.1, -0.685, -0.134]) + 0.1 * ca.vertcat(c, 0, s), 0.1 * w * ca.vertcat(-s, 0, c),
            -0.1 * w**2 * ca.vertcat(c, 0, s))


def test_a_pose_law_with_the_rate_of_e_o_dropped_is_caught(puma, monkeypatch):
    """The same check with d e_o/dt = omega (E = I) in the law: qrdd is no longer d/dt qrd."""
    import rrarm.control.opspace as opspace
    real = opspace.pose_coordinates
    monkeypatch.setattr(opspace, "pose_coordinates", lambda *a: (real(*a)[0], ca.DM.eye(3)))
    with pytest.raises(AssertionError):
        test_pose_law_Vdot_is_minus_s_KD_s_and_qrdd_is_the_derivative_of_qrd(puma)


BASE = {"name": "t", "robot": "puma560", "plant": {"type": "arm", "q0": list(Q0)},
        "reference": {"type": "circle", "center": [0.1, -0.685, -0.134], "radius": 0.1, "period": 4.0, "plane": "xz"},
        "controller": {"type": "opspace", "orientation_d": list(R_D)}, "simulation": {"t_final": 4.0}}


def test_pose_scenarios_are_checked_in_one_line(puma):
    parse_scenario(BASE)
    missing = {**BASE, "controller": {"type": "opspace"}}
    with pytest.raises(ScenarioError, match=r"controller\.orientation_d: required on robot puma560"):
        parse_scenario(missing)
    elbow = {**BASE, "robot": "elbow3", "plant": {"type": "arm", "q0": [0.24498, 0.77962, -1.63333]},
             "reference": {"type": "circle", "center": [0.6, 0.0, 0.45], "radius": 0.15, "period": 4.0, "plane": "yz"}}
    with pytest.raises(ScenarioError, match=r"controller\.orientation_d: robot elbow3's task has no spatial orientation"):
        parse_scenario(elbow)
    # the wrist singularity q5 = 0: the orientation of the arm's q0 with the wrist stretched is refused
    stretched = Q0.copy()
    stretched[4] = 0.0
    flat = {**BASE, "controller": {"type": "opspace",
                                   "orientation_d": list(rotation_vector(puma.pose(stretched)[:3, :3]))}}
    with pytest.raises(ScenarioError, match=r"reference: the desired task path comes near a singular configuration"):
        parse_scenario(flat)
