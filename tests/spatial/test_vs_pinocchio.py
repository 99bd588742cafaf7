"""The generated spatial robots (elbow3, puma560, and elbow3.urdf derived here) against Pinocchio
models built from the same files (tests/spatial/pin_models.py), at random states and random
physical parameters: H (crba), C qd (nle - gravity), Hdot = C + C^T (Pinocchio's dM/dt, so
Hdot - 2C is skew), G, forward (aba) and inverse (rnea) dynamics, the tip pose, J and Jdot, and
Pinocchio's joint torque regressor times its parameters against Y(q, qd, qd, qdd) theta."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import rrarm
from tests.spatial import pin_models

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-10
STATES = 8


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def random_parameters(names, n, rng) -> dict:
    """A physical random robot: m > 0, c anywhere near the link, I_C = Q diag(a) Q^T with the
    principal moments of a mass cloud (a_x = y2 + z2, ...: the triangle inequality holds), d >= 0."""
    out = {}
    for i in range(1, n + 1):
        x = rng.uniform(0.05, 0.5, 3) ** 2
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag([x[1] + x[2], x[0] + x[2], x[0] + x[1]]) @ Q.T
        out[f"m{i}"] = rng.uniform(0.2, 10.0)
        out.update({f"c{a}{i}": rng.uniform(-0.3, 0.3) for a in "xyz"})
        out.update({f"I{k}{i}": I["xyz".index(k[0]), "xyz".index(k[1])] for k in pin_models.INERTIA})
        out[f"d{i}"] = rng.uniform(0, 2)
    assert set(out) == set(names)
    return out


@pytest.fixture(scope="module")
def elbow3_urdf(tmp_path_factory):
    from derive.cli import main
    out = tmp_path_factory.mktemp("urdf") / "elbow3_urdf"
    assert main([str(ROOT / "robots" / "elbow3.urdf"), "--tip", "tool0", "--out", str(out)]) == 0
    return out


def cases(elbow3_urdf):
    yield "elbow3", ROOT / "robots" / "elbow3.yaml"
    yield "puma560", ROOT / "robots" / "puma560.yaml"
    yield elbow3_urdf, ROOT / "robots" / "elbow3.urdf"


def configuration(model, q):
    """Pinocchio's q: a continuous (unbounded revolute) joint is (cos q, sin q)."""
    out = []
    for i in range(1, model.njoints):
        out += [np.cos(q[i - 1]), np.sin(q[i - 1])] if model.joints[i].nq == 2 else [q[i - 1]]
    return np.array(out)


def pin_model(robot, source: Path, params: dict):
    if source.suffix == ".urdf":
        model, tip = pin_models.urdf_model(source, "tool0")
        # rrarm's last link frame is the tip's (tool0): Pinocchio's body of joint n is in link3's.
        for i in range(1, robot.n + 1):
            I = pin_models._inertia(params, i)
            model.inertias[i] = model.frames[tip].placement.act(I) if i == robot.n else I
        return model, tip
    return pin_models.dh_model(source, params)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_dynamics_and_kinematics_match_pinocchio(which, elbow3_urdf):
    name, source = list(cases(elbow3_urdf))[which]
    base = rrarm.Robot.load(name)
    rng = np.random.default_rng(100 + which)
    for k in range(STATES):
        params = base.parameters if k == 0 else random_parameters(base.parameter_names, base.n, rng)
        robot = base.with_parameters(**params)
        model, tip = pin_model(robot, source, params)
        data = model.createData()
        n = robot.n
        q, qd, qdd, tau = rng.uniform(-np.pi, np.pi, (4, n))
        D = np.diag([params[f"d{i}"] for i in range(1, n + 1)])
        qr, q = q, configuration(model, q)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert rel(robot.H(qr), M) < TOL
        g = pin.computeGeneralizedGravity(model, data, q)
        assert rel(robot.G(qr), g) < TOL
        C = robot.C(qr, qd)
        assert rel(C @ qd, pin.nonLinearEffects(model, data, q, qd) - g) < TOL
        Cp = pin.computeCoriolisMatrix(model, data, q, qd)
        assert rel(C + C.T, Cp + Cp.T) < TOL               # = dH/dt: Hdot - 2C skew
        assert rel(robot.D, D) == 0
        assert rel(robot.inverse_dynamics(qr, qd, qdd), pin.rnea(model, data, q, qd, qdd) + D @ qd) < TOL
        assert rel(robot.forward_dynamics(qr, qd, tau), pin.aba(model, data, q, qd, tau - D @ qd)) < TOL
        pin.framesForwardKinematics(model, data, q)
        assert rel(robot.pose(qr), data.oMf[tip].homogeneous) < TOL
        assert rel(robot.fk(qr), data.oMf[tip].translation) < TOL
        pin.computeJointJacobians(model, data, q)
        assert rel(robot.J(qr), pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)) < TOL
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.framesForwardKinematics(model, data, q)
        Jdot = pin.getFrameJacobianTimeVariation(model, data, tip, pin.LOCAL_WORLD_ALIGNED)
        assert rel(robot.Jdot(qr, qd), Jdot) < TOL
        # Pinocchio's regressor: parameters per joint (m, m c, inertia about the joint frame, in
        # the order xx xy yy xz yz zz) of its own model.
        Yp = pin.computeJointTorqueRegressor(model, data, q, qd, qdd)
        pi = np.concatenate([model.inertias[i].toDynamicParameters() for i in range(1, n + 1)])
        assert rel(robot.Y(qr, qd, qd, qdd) @ robot.theta, Yp @ pi) < TOL
        assert rel(robot.Y_friction(qr, qd, qd, qdd) @ robot.theta_friction, Yp @ pi + D @ qd) < TOL


def test_broken_christoffel_is_caught(elbow3_urdf):
    """The C + C^T check above can fail: the other factorisation C' = C + S with S qd = 0 and S
    not skew gives the same C qd but a different C + C^T."""
    robot = rrarm.Robot.load("puma560")
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-1, 1, (2, 6))
    model, _ = pin_models.dh_model(ROOT / "robots" / "puma560.yaml", robot.parameters)
    data = model.createData()
    Cp = pin.computeCoriolisMatrix(model, data, q, qd)
    u = rng.normal(size=6)
    S = np.outer(u, np.cross(qd[:3], u[:3]).tolist() + [0, 0, 0])   # S qd = u (w . qd) = 0
    C_bad = robot.C(q, qd) + S
    assert rel(C_bad @ qd, robot.C(q, qd) @ qd) < 1e-12
    assert rel(C_bad + C_bad.T, Cp + Cp.T) > 1e-3


def christoffel_C(model, q, qd, h=1e-5):
    """C_ij = sum_k 1/2 (dH_ij/dq_k + dH_ik/dq_j - dH_jk/dq_i) qd_k, dH/dq by central differences of
    Pinocchio's crba (no rrarm code)."""
    data = model.createData()

    def H(x):
        M = pin.crba(model, data, x)
        return np.triu(M) + np.triu(M, 1).T
    n = len(q)
    dH = np.array([(H(q + h * e) - H(q - h * e)) / (2 * h) for e in np.eye(n)])     # dH[k] = dH/dq_k
    return 0.5 * (np.einsum("kij,k->ij", dH, qd) + np.einsum("jik,k->ij", dH, qd) - np.einsum("ijk,k->ij", dH, qd))


def test_regressor_with_a_reference_velocity_apart_from_qd():
    """Y(q, qd, qrd, qrdd) theta = H qrdd + C(q, qd) qrd + G with C the Christoffel C (qrd != qd: the
    two velocities of derive/spatial/dynamics.py::reference_rnea), H, G from Pinocchio and C from
    differences of Pinocchio's H; another factorisation C + S (S qd = 0, S not skew) is told apart."""
    robot = rrarm.Robot.load("puma560")
    model, _ = pin_models.dh_model(ROOT / "robots" / "puma560.yaml", robot.parameters)
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, qd, qrd, qrdd = rng.uniform(-np.pi, np.pi, (4, 6))
        H = pin.crba(model, data, q)
        H = np.triu(H) + np.triu(H, 1).T
        G = pin.computeGeneralizedGravity(model, data, q)
        C = christoffel_C(model, q, qd)
        Y_theta = robot.Y(q, qd, qrd, qrdd) @ robot.theta
        assert rel(Y_theta, H @ qrdd + C @ qrd + G) < 1e-7
        u = rng.normal(size=6)
        S = np.outer(u, np.cross(qd[:3], u[:3]).tolist() + [0, 0, 0])   # S qd = 0
        assert rel(Y_theta, H @ qrdd + (C + S) @ qrd + G) > 1e-3
