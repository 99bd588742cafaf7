"""Every shipped robot against Pinocchio built independently from the same description, at random
parameters and states: H, C qd + G, G, forward and inverse dynamics, fk, J, Jdot; the regressor
identity; Pinocchio's joint-torque regressor; the base-parameter count; skew-symmetry of
Hdot - 2C.

The Pinocchio model is built here from the description's numbers, not from rrarm's manifest:
joint i sits at the previous link's tip (L_{i-1}, 0, 0), turned by the joint's fixed angle about
z; a revolute joint is JointModelRZ, a prismatic one JointModelPX (it slides along the turned x
axis); link i has its centre of mass at (lc_i, 0, 0) and rotational inertia I_i about z; the tip
frame is at (L_n, 0, 0); gravity (0, -g, 0).  Pinocchio has no viscous friction: D qd is added
where it enters.  A robot with joint terms (docs/robots.md, "Joint terms"; planar3_geared): the
reflected armature Im_i gear_i^2, computed here from the parameters, is Pinocchio's
``model.armature`` (added to the diagonal of M by crba, aba and rnea), and the Coulomb friction and
offsets F = Fc tanh(qd / eps) + offset, written here in NumPy, are added where they enter, as D qd.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

import rrarm
from rrarm.model.generated import manifest, robot_folder, shipped_robots
from rrarm.model.robot import Robot

pin = pytest.importorskip("pinocchio")

ROBOTS = [r for r in shipped_robots() if manifest(r).get("kind") != "spatial"]   # spatial ones: tests/spatial/
DRAWS, STATES = 4, 50
RTOL = 1e-10


def rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pinocchio_model(description: dict, params: dict):
    links = description["links"]
    model = pin.Model()
    parent, at = 0, np.zeros(3)
    for i, link in enumerate(links, start=1):
        joint = pin.JointModelRZ() if link.get("joint", "revolute") == "revolute" else pin.JointModelPX()
        placement = pin.SE3(rz(link.get("angle", 0.0)), at)
        jid = model.addJoint(parent, joint, placement, f"joint{i}")
        inertia = pin.Inertia(params[f"m{i}"], np.array([params[f"lc{i}"], 0.0, 0.0]),
                              np.diag([0.0, 0.0, params[f"I{i}"]]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent, at = jid, np.array([params[f"L{i}"], 0.0, 0.0])
    tip = model.addFrame(pin.Frame("tip", parent, 0, pin.SE3(np.eye(3), at), pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion(np.array([0.0, -params["g"], 0.0]), np.zeros(3))
    if "Im1" in params:
        model.armature = np.array([params[f"Im{i}"] * params[f"gear{i}"] ** 2 for i in range(1, len(links) + 1)])
    return model, model.createData(), tip


def joint_torques(params: dict, qd) -> np.ndarray:
    """F = Fc_i tanh(qd_i / eps) + offset_i of the parameters (zero for a robot without them)."""
    n = len(qd)
    out = np.zeros(n)
    if "Fc1" in params:
        out += np.array([params[f"Fc{i}"] for i in range(1, n + 1)]) * np.tanh(np.asarray(qd) / params["eps"])
    if "offset1" in params:
        out += np.array([params[f"offset{i}"] for i in range(1, n + 1)])
    return out


def random_parameters(robot: Robot, rng) -> dict:
    out = {}
    for name in robot.parameter_names:
        base = name.rstrip("0123456789")
        if base == "lc":
            continue
        out[name] = {"m": rng.uniform(0.3, 5.0), "L": rng.uniform(0.2, 2.0), "I": rng.uniform(0.0, 1.0),
                     "g": rng.uniform(1.0, 15.0), "d": rng.uniform(0.0, 3.0), "Im": rng.uniform(0.0, 1e-3),
                     "gear": rng.uniform(1.0, 60.0), "Fc": rng.uniform(0.0, 3.0), "offset": rng.uniform(-1.0, 1.0),
                     "eps": rng.uniform(0.05, 1.0)}[base]
    for i in range(1, robot.n + 1):
        out[f"lc{i}"] = out[f"L{i}"] * rng.uniform(0.1, 1.0)
    return out


def random_state(robot: Robot, rng):
    q = np.array([rng.uniform(-np.pi, np.pi) if j == "revolute" else rng.uniform(-0.5, 0.5)
                  for j in robot.joint_types])
    qd, qdd, tau = rng.uniform(-2, 2, (3, robot.n))
    return q, qd, qdd, 10 * tau


def rel(got, ref) -> float:
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, (got.shape, ref.shape)
    return float(np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1e-12))


@pytest.fixture(scope="module", params=ROBOTS)
def cases(request):
    name = request.param
    description = yaml.safe_load((robot_folder(name) / "description.yaml").read_text())
    rng = np.random.default_rng(sum(map(ord, name)))
    out = []
    for _ in range(DRAWS):
        robot = Robot.load(name, **random_parameters(Robot.load(name), rng))
        model, data, tip = pinocchio_model(description, robot.parameters)
        out.append((robot, model, data, tip, [random_state(robot, rng) for _ in range(STATES)]))
    return name, out


def test_shipped_robots_include_the_issue_robots():
    assert {"rr", "planar3", "rp", "planar3_geared"} <= set(ROBOTS)


def test_dynamics_and_kinematics_against_pinocchio(cases):
    name, draws = cases
    worst = {}
    for robot, model, data, tip, states in draws:
        D = robot.D
        for q, qd, qdd, tau in states:
            F = joint_torques(robot.parameters, qd)
            M = pin.crba(model, data, q).copy()
            M = np.triu(M) + np.triu(M, 1).T
            pin.forwardKinematics(model, data, q, qd)
            pin.updateFramePlacements(model, data)
            pin.computeJointJacobians(model, data, q)
            J = pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)[:2].copy()
            fk = data.oMf[tip].translation[:2].copy()
            pin.computeJointJacobiansTimeVariation(model, data, q, qd)
            Jdot = pin.getFrameJacobianTimeVariation(model, data, tip, pin.LOCAL_WORLD_ALIGNED)[:2].copy()
            pairs = {
                "H": (robot.H(q), M),
                "C qd + G": (robot.C(q, qd) @ qd + robot.G(q), pin.nonLinearEffects(model, data, q, qd)),
                "G": (robot.G(q), pin.computeGeneralizedGravity(model, data, q)),
                "forward_dynamics": (robot.forward_dynamics(q, qd, tau), pin.aba(model, data, q, qd, tau - D @ qd - F)),
                "inverse_dynamics": (robot.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd) + D @ qd + F),
                "fk": (robot.fk(q), fk), "J": (robot.J(q), J), "Jdot": (robot.Jdot(q, qd), Jdot),
            }
            for key, (got, ref) in pairs.items():
                worst[key] = max(worst.get(key, 0.0), rel(got, ref))
    bad = {k: v for k, v in worst.items() if v > RTOL}
    assert not bad, f"{name}: relative errors against Pinocchio above {RTOL:g}: {bad}"


def test_regressor_identity_and_pinocchio_regressor(cases):
    """Y theta = H qrdd + C qrd + G (+ D qrd + F(qd)); and Pinocchio's computeJointTorqueRegressor
    times its dynamic parameters (which have no armature) plus armature * qdd equals
    Y(q, qd, qd, qdd) theta = rnea."""
    name, draws = cases
    for robot, model, data, tip, states in draws:
        pi = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
        for q, qd, qdd, _ in states[:10]:
            F = joint_torques(robot.parameters, qd)
            qrd, qrdd = qd[::-1].copy() * 0.7, qdd * 1.3
            expected = robot.H(q) @ qrdd + robot.C(q, qd) @ qrd + robot.G(q)
            assert rel(robot.Y(q, qd, qrd, qrdd) @ robot.theta, expected) < RTOL, name
            assert rel(robot.Y_friction(q, qd, qrd, qrdd) @ robot.theta_friction, expected + robot.D @ qrd + F) < RTOL
            assert rel(robot.Y_b(q, qd, qrd, qrdd) @ robot.theta_b, expected) < RTOL
            Y_pin = pin.computeJointTorqueRegressor(model, data, q, qd, qdd)
            assert rel(robot.Y(q, qd, qd, qdd) @ robot.theta, Y_pin @ pi + model.armature * qdd) < RTOL, name


def test_base_parameter_count_is_the_numerical_rank(cases):
    name, draws = cases
    robot = draws[0][0]
    rng = np.random.default_rng(7)
    rows = []
    for _ in range(60):
        q, qd, qdd, _ = random_state(robot, rng)
        rows.append(robot.Y(q, qd, rng.uniform(-2, 2, robot.n), qdd))
    W = np.vstack(rows)
    rank = np.linalg.matrix_rank(W, tol=1e-9 * np.linalg.norm(W, 2))
    assert rank == len(robot.theta_b) == len(robot.manifest["theta_b"]), (name, rank, len(robot.theta_b))


def test_Hdot_minus_2C_is_skew_symmetric(cases):
    """Hdot by central differences along qd (error ~1e-9): N = Hdot - 2C, x^T N x = 0."""
    name, draws = cases
    robot = draws[0][0]
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(20):
        q, qd, _, _ = random_state(robot, rng)
        Hdot = (robot.H(q + h * qd) - robot.H(q - h * qd)) / (2 * h)
        N = Hdot - 2 * robot.C(q, qd)
        assert np.max(np.abs(N + N.T)) < 1e-6 * max(1.0, np.max(np.abs(N))), name


def test_comparison_detects_a_wrong_model(cases):
    """Broken variant: a Pinocchio model with the last link's centre of mass moved disagrees."""
    name, draws = cases
    robot, model, data, tip, states = draws[0]
    description = yaml.safe_load((robot_folder(name) / "description.yaml").read_text())
    wrong = dict(robot.parameters, **{f"lc{robot.n}": robot.parameters[f"lc{robot.n}"] * 1.5})
    model_w, data_w, _ = pinocchio_model(description, wrong)
    q = states[0][0]
    assert rel(robot.G(q), pin.computeGeneralizedGravity(model_w, data_w, q)) > 1e-3


def test_armature_is_the_reflected_rotor_inertia_on_H_diagonal():
    """planar3_geared against Pinocchio without its armature: H differs by diag(Im gear^2) exactly
    (and so is not H of the rigid links alone: the broken variant of the comparison above)."""
    robot = Robot.load("planar3_geared")
    description = yaml.safe_load((robot_folder("planar3_geared") / "description.yaml").read_text())
    params = robot.parameters
    rigid = {k: v for k, v in params.items() if not k.startswith(("Im", "gear"))}
    model, data, _ = pinocchio_model(description, rigid)
    reflected = np.array([params[f"Im{i}"] * params[f"gear{i}"] ** 2 for i in range(1, 4)])
    assert np.allclose(reflected, [0.75, 0.32, 0.09], rtol=1e-12)      # the description's comment
    q = np.array([0.3, -0.7, 1.1])
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    assert rel(robot.H(q) - M, np.diag(reflected)) < RTOL
    assert rel(robot.H(q), M) > 1e-3


def test_standard_parametrisation_has_fewer_base_parameters_than_eq22():
    """The issue's count: with known lengths and gravity, 2 per link (rr: 4 instead of 5)."""
    assert len(Robot.load("rr_standard").theta_b) == 4
    assert len(Robot.load("rr").theta_b) == 5
    assert len(Robot.load("planar3").theta_b) == 6


def test_two_robots_in_one_process():
    a, b = rrarm.RRArm(), Robot.load("planar3")
    assert a.H([0.1, 0.2]).shape == (2, 2) and b.H([0.1, 0.2, 0.3]).shape == (3, 3)
    assert np.allclose(Robot.load("rr").H([0.3, -0.2]), a.H([0.3, -0.2]), rtol=0, atol=0)
    # and rr's H is still the textbook one after planar3's binding loaded beside it
    pr, c2 = a.parameters, np.cos(-0.2)
    m1, m2, L1, lc1, lc2, I1, I2 = (pr[k] for k in ("m1", "m2", "L1", "lc1", "lc2", "I1", "I2"))
    h12 = m2 * (lc2**2 + L1 * lc2 * c2) + I2
    H = [[m1 * lc1**2 + I1 + I2 + m2 * (L1**2 + lc2**2 + 2 * L1 * lc2 * c2), h12], [h12, m2 * lc2**2 + I2]]
    np.testing.assert_allclose(a.H([0.3, -0.2]), H, rtol=1e-14)
