"""Spatial robots: base parameters, the payload, the DH and URDF descriptions of one robot, the
stick figure; the numbers come from Pinocchio-free identities computed here."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import rrarm
from rrarm.analysis.kinematics import Chain

ROOT = Path(__file__).resolve().parents[2]


def stacked(robot, Y, rng, samples=40):
    return np.vstack([Y(*rng.uniform(-np.pi, np.pi, (4, robot.n))) for _ in range(samples)])


@pytest.mark.parametrize("name", ["elbow3", "puma560"])
def test_base_parameter_count_is_the_numerical_rank(name):
    robot = rrarm.Robot.load(name)
    rng = np.random.default_rng(11)
    W = stacked(robot, robot.Y, rng)
    # QR with column pivoting: rank = number of |R_kk| above the tolerance.
    _, R, _ = scipy.linalg.qr(W, pivoting=True, mode="economic")
    d = np.abs(np.diag(R))
    rank = int((d > 1e-9 * d[0]).sum())
    assert len(robot.theta_b) == rank
    Wb = stacked(robot, robot.Y_b, np.random.default_rng(12))
    assert np.linalg.matrix_rank(Wb) == rank                    # Y_b has full column rank
    q, qd, qrd, qrdd = rng.uniform(-2, 2, (4, robot.n))
    tau = robot.Y(q, qd, qrd, qrdd) @ robot.theta
    assert np.abs(robot.Y_b(q, qd, qrd, qrdd) @ robot.theta_b - tau).max() <= 1e-9 * np.abs(tau).max()


def test_shipped_base_counts():
    """Textbook counts: the 3-DOF elbow arm has 1 + 7 + 7 (link 1 turns about a fixed axis: only
    its moment about that axis), the PUMA 560's 6 revolute joints 36 (without friction)."""
    assert len(rrarm.Robot.load("elbow3").theta_b) == 15
    assert len(rrarm.Robot.load("puma560").theta_b) == 36


@pytest.mark.parametrize("name", ["elbow3", "puma560"])
def test_payload_is_a_point_mass_at_the_tip(name):
    """With a point mass at the tip: H' = H + mass Jv^T Jv, G' = G - mass Jv^T g (Jv the tip's
    linear Jacobian), the other links unchanged."""
    robot = rrarm.Robot.load(name)
    heavy = robot.with_payload(1.7)
    g = np.array(robot.manifest["spatial"]["gravity"])
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        Jv = robot.J(q)[:3]
        assert np.allclose(heavy.H(q), robot.H(q) + 1.7 * Jv.T @ Jv, rtol=0, atol=1e-12)
        assert np.allclose(heavy.G(q), robot.G(q) - 1.7 * Jv.T @ g, rtol=0, atol=1e-11)
    assert rrarm.Robot.load(name).with_payload(0.0).parameters == pytest.approx(robot.parameters)


def test_dh_and_urdf_give_the_same_dynamics(tmp_path):
    from derive.cli import main
    out = tmp_path / "elbow3_urdf"
    assert main([str(ROOT / "robots" / "elbow3.urdf"), "--tip", "tool0", "--out", str(out)]) == 0
    dh, urdf = rrarm.Robot.load("elbow3"), rrarm.Robot.load(out)
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 3))
        for f, args in (("H", (q,)), ("C", (q, qd)), ("G", (q,)), ("fk", (q,)), ("pose", (q,)), ("J", (q,)),
                        ("Jdot", (q, qd)), ("inverse_dynamics", (q, qd, qdd))):
            a, b = getattr(dh, f)(*args), getattr(urdf, f)(*args)
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(a).max()), f
    assert np.array_equal(dh.D, urdf.D)
    assert len(dh.theta_b) == len(urdf.theta_b)


@pytest.mark.parametrize("name", ["elbow3", "puma560"])
def test_stick_figure_ends_at_the_tip(name):
    robot = rrarm.Robot.load(name)
    chain = Chain.of(robot)
    Q = np.random.default_rng(2).uniform(-np.pi, np.pi, (6, robot.n))
    origins, tips = chain.points(Q)
    assert origins.shape == tips.shape == (6, robot.n, 2)
    for k in range(6):
        assert np.allclose(tips[k, -1], robot.fk(Q[k])[[0, 2]], rtol=0, atol=1e-12)
    assert chain.reach(Q) >= np.abs(tips).max()


def test_manifest_has_the_pose_task_and_records_the_lemmas():
    info = rrarm.Robot.load("puma560").manifest
    assert info["task"]["coordinates"] == ["x", "y", "z", "wx", "wy", "wz"] and "orientation" in info["task"]
    assert info["lemmas"] == {"regressor_identity": True, "regressor_identity_friction": True,
                              "skew_symmetry": True, "inertia_symmetric": True}
