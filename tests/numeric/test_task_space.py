"""Operational-space and force control on any robot with square task coordinates (derive/task.py,
rrarm.control.task_space, docs/design.md §6): the generated task functions against finite
differences, the law's Y_x against rr's generated rrarm_rr_Yx, Vdot = -s^T K_D s on planar3 and rp
(independent NumPy from the robot's H, C, G and the task functions), the wall plant of any robot,
the path checks (annulus, wrist, inverse kinematics), and the refusal of robots without a square
task (1 and 4 joints, derived here)."""
from __future__ import annotations

import copy

import casadi as ca
import numpy as np
import pytest

import rrarm
from rrarm.control import ForceControl, OperationalSpace
from rrarm.scenario.schema import ScenarioError, parse_scenario

ROBOTS = ["rr", "rr_standard", "planar3", "rp"]


def _q(rng, robot):
    """A random configuration away from det J = 0 (|sin q2| >= 0.3; rp: a positive extension)."""
    q = rng.uniform(-2, 2, robot.n)
    if robot.joint_types[1] == "revolute":
        q[1] = np.sign(q[1] + 1e-12) * rng.uniform(0.3, 2.8)
    else:
        q[1] = rng.uniform(-0.5, 0.5)
    return q


@pytest.mark.parametrize("name", ROBOTS)
def test_task_functions_against_finite_differences(name):
    robot = rrarm.Robot.load(name)
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        q, qd = _q(rng, robot), rng.normal(size=robot.n)
        x = robot.task_x(q)
        np.testing.assert_allclose(x[:2], robot.fk(q), atol=1e-14)         # the tip position first
        if robot.n == 3:
            assert x[2] == pytest.approx(q.sum())                          # phi = q1 + q2 + q3 (no fixed angles)
        J_fd = np.column_stack([(robot.task_x(q + h * e) - robot.task_x(q - h * e)) / (2 * h) for e in np.eye(robot.n)])
        np.testing.assert_allclose(robot.task_J(q), J_fd, atol=1e-8)
        Jdot_fd = (robot.task_J(q + h * qd) - robot.task_J(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(robot.task_Jdot(q, qd), Jdot_fd, atol=1e-7)


def _law(robot, **kw):
    n, p = robot.n, len(robot.theta_names)
    rng = np.random.default_rng(5)
    A = rng.normal(size=(n, n))
    return OperationalSpace(K_D=50 * np.eye(n) + A @ A.T, lam=np.diag(rng.uniform(5, 12, n)),
                            Gamma=np.diag(rng.uniform(5, 50, p)), theta_hat0=np.zeros(p), model=robot,
                            phi_d=0.3 if n == 3 else None, **kw)


def test_the_law_Yx_is_rr_generated_Yx():
    """The generic Y_x = J^-T Y(q, qd, J^-1 xrd, J^-1 (xrdd - Jdot J^-1 xrd)) of the law equals the
    closed form derived symbolically for rr (derive/opspace.py) at the law's own xrd, xrdd."""
    arm = rrarm.RRArm()
    robot = arm.robot if hasattr(arm, "robot") else rrarm.Robot.load("rr")
    ctl = _law(robot)
    rng = np.random.default_rng(9)
    for _ in range(10):
        q, qd = _q(rng, robot), rng.normal(size=2)
        x_d, xd_d, xdd_d = robot.task_x(q) + rng.normal(0, 0.05, 2), rng.normal(size=2), rng.normal(size=2)
        _, _, aux = ctl.task_law(ca.DM(q), ca.DM(qd), ca.DM.zeros(9), ca.DM(x_d), ca.DM(xd_d), ca.DM(xdd_d))
        x_e, xd_e = robot.task_x(q) - x_d, robot.task_J(q) @ qd - xd_d
        xrd, xrdd = xd_d - ctl.lam @ x_e, xdd_d - ctl.lam @ xd_e
        np.testing.assert_allclose(np.array(aux["Yx"]), arm.Yx(q, qd, xrd, xrdd), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["planar3", "rp", "rr_standard"])
def test_opspace_Vdot_is_minus_s_KD_s_on_other_robots(name):
    """Along the true plant: Vdot = s^T M_x sdot + 1/2 s^T Mdot_x s + theta_tilde^T Gamma^-1 theta_hat_dot
    = -s^T K_D s with M_x = J^-T H J^-1 (NumPy from the robot's H and task Jacobian)."""
    robot = rrarm.Robot.load(name)
    ctl, n = _law(robot), robot.n
    theta = robot.theta
    Gi = np.linalg.inv(ctl.Gamma)
    rng = np.random.default_rng(3)

    def Mx(q):
        Ji = np.linalg.inv(robot.task_J(q))
        return Ji.T @ robot.H(q) @ Ji

    for _ in range(10):
        q, qd = _q(rng, robot), rng.normal(size=n)
        theta_hat = theta + rng.normal(0, 2, len(theta))
        x_d = robot.task_x(q) + rng.normal(0, 0.05, n)
        xd_d, xdd_d = rng.normal(0, 0.5, n), rng.normal(0, 2, n)
        ref = {"x_d": ca.DM(x_d[:2]), "xd_d": ca.DM(xd_d[:2]), "xdd_d": ca.DM(xdd_d[:2])}
        if n == 3:       # the law holds phi at phi_d with zero rate: the reference for phi is (0.3, 0, 0)
            x_d[2], xd_d[2], xdd_d[2] = 0.3, 0.0, 0.0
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


def test_wall_plant_of_planar3_is_the_arm_plus_the_contact_force():
    s = parse_scenario({"name": "w", "robot": "planar3",
                        "plant": {"type": "arm_wall", "wall_x": 1.1, "k_e": 5000.0, "q0": [-0.5989, 2.4691, -1.6702]},
                        "reference": {"type": "force_profile", "y_d": 0.3}, "simulation": {"t_final": 0.1},
                        "controller": {"type": "force", "k_e": 5000.0, "wall_x": 1.1, "phi_d": 0.2}})
    plant = s.build_plant()
    robot = plant.robot
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd, tau = rng.normal(0, 1, 3), rng.normal(size=3), rng.normal(size=3)
        x_tip = robot.fk(q)[0]
        f_e = 5000.0 * max(0.0, x_tip - 1.1)
        expected = robot.forward_dynamics(q, qd, tau + robot.J(q).T @ np.array([-f_e, 0.0]))
        xdot = np.array(plant.dynamics(ca.DM([*q, *qd]), ca.DM(tau), ca.DM(robot.p))).ravel()
        np.testing.assert_allclose(xdot[3:], expected, rtol=1e-10, atol=1e-10)
        assert float(plant.logged(ca.DM([*q, *qd]))["f_e"]) == pytest.approx(f_e)


BASE = {"name": "t", "robot": "planar3", "plant": {"type": "arm", "q0": [-0.4001, 1.8090, -1.4089]},
        "reference": {"type": "circle", "center": [1.3, 0.4], "radius": 0.25, "period": 4.0},
        "controller": {"type": "opspace", "phi_d": 0.0}, "simulation": {"t_final": 5.0}}


def _refused(data) -> str:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return str(err.value)


def test_planar3_wrist_path_is_checked_on_the_annulus():
    parse_scenario(BASE)                                   # the shipped opspace_planar3 path: accepted
    far = copy.deepcopy(BASE)
    far["reference"]["center"] = [2.0, 0.4]                # wrist at ~1.75 m > L1 + L2 = 1.8 m - 0.05 m
    assert "the desired wrist (tip - 0.5 m along phi_d) path" in _refused(far)
    folded = copy.deepcopy(BASE)
    folded["reference"].update(center=[0.5, 0.0], radius=0.05)   # wrist near the base: inside |L1 - L2|
    assert "wrist" in _refused(folded) and "workspace" in _refused(folded)


def test_rp_path_is_followed_by_inverse_kinematics():
    rp = {"name": "t", "robot": "rp", "plant": {"type": "arm", "q0": [0.2111, -0.0682]},
          "reference": {"type": "circle", "center": [1.2, 0.3], "radius": 0.2, "period": 4.0},
          "controller": {"type": "opspace"}, "simulation": {"t_final": 5.0}}
    parse_scenario(rp)
    near = copy.deepcopy(rp)
    near["reference"].update(center=[0.0, 0.0], radius=0.1)      # |tip| = 0.1 m: w = r / L1 = 0.1 < w0
    text = _refused(near)
    assert "comes near a singular configuration at t = 0 s" in text and "0.1 < singularity.w0 = 0.2" in text


def test_a_path_walked_once_is_not_walked_again_unless_something_it_depends_on_changed(monkeypatch):
    """The inverse-kinematics walk's verdict is kept per robot, path, start and bounds: the same
    scenario parsed twice walks once; another start, another path or another robot walks again,
    and a refused path stays refused."""
    from rrarm.model import workspace
    walks = []
    real = workspace._check_task_path
    monkeypatch.setattr(workspace, "_VERDICTS", {})
    monkeypatch.setattr(workspace, "_check_task_path", lambda *a, **k: walks.append(1) or real(*a, **k))
    rp = {"name": "t", "robot": "rp", "plant": {"type": "arm", "q0": [0.2111, -0.0682]},
          "reference": {"type": "circle", "center": [1.2, 0.3], "radius": 0.2, "period": 4.0},
          "controller": {"type": "opspace"}, "simulation": {"t_final": 5.0}}
    parse_scenario(rp)
    parse_scenario(copy.deepcopy(rp))
    assert len(walks) == 1
    moved = copy.deepcopy(rp)
    moved["plant"]["q0"] = [0.2, -0.07]
    parse_scenario(moved)
    assert len(walks) == 2
    near = copy.deepcopy(rp)
    near["reference"].update(center=[0.0, 0.0], radius=0.1)
    first, second = _refused(near), _refused(copy.deepcopy(near))
    assert first == second and "comes near a singular configuration" in first and len(walks) == 3
    heavier = copy.deepcopy(rp)
    heavier["plant"]["params"] = {"m2": 3.0}
    parse_scenario(heavier)
    assert len(walks) == 4


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["controller"].pop("phi_d"), "controller.phi_d: required on robot planar3"),
    (lambda d: d.update(robot="rp", plant={"type": "arm"}), "controller.phi_d: robot rp's task coordinates are x, y"),
    (lambda d: d["controller"].update(K_D=[1.0, 2.0]), "controller.K_D"),
    (lambda d: d["controller"].update(Gamma=np.eye(6).tolist()), "controller.Gamma"),
    (lambda d: d["controller"].update(elbow=-1), "controller.elbow: -1, but plant.q0 has sin q2"),
    (lambda d: d.update(plant={"type": "rr_arm_wall", "wall_x": 1.6, "k_e": 10.0}), "use type arm_wall for robot planar3"),
])
def test_bad_task_scenarios_on_planar3(edit, words):
    data = copy.deepcopy(BASE)
    edit(data)
    assert words in _refused(data)


@pytest.fixture(scope="module")
def unsquare_robots(tmp_path_factory):
    """A 1-link and a 4-link planar arm, derived by rrarm-derive (no square task coordinates)."""
    from derive.cli import main
    out = {}
    for name, lengths in (("pendulum", [1.0]), ("planar4", [1.0, 0.8, 0.6, 0.4])):
        folder = tmp_path_factory.mktemp(name)
        desc = folder / f"{name}.yaml"
        links = "\n".join(f"  - {{joint: revolute, length: {L}, mass: 2.0}}" for L in lengths)
        desc.write_text(f"name: {name}\ntheta: standard\nlinks:\n{links}\n")
        assert main([str(desc), "--out", str(folder / "out")]) == 0
        out[name] = (folder / "out", len(lengths))
    return out


@pytest.mark.parametrize("ctype", ["opspace", "force"])
@pytest.mark.parametrize("name", ["pendulum", "planar4"])
def test_task_controllers_are_refused_without_square_task(unsquare_robots, name, ctype):
    folder, n = unsquare_robots[name]
    plant = {"type": "arm"} if ctype == "opspace" else {"type": "arm_wall", "wall_x": 1.0, "k_e": 10.0}
    reference = ({"type": "circle", "center": [0.5, 0.0], "radius": 0.1, "period": 4.0} if ctype == "opspace"
                 else {"type": "force_profile", "y_d": 0.1})
    text = _refused({"name": "t", "robot": str(folder), "plant": plant, "reference": reference,
                     "controller": {"type": ctype, **({"k_e": 10.0, "wall_x": 1.0} if ctype == "force" else {})},
                     "simulation": {"t_final": 1.0}})
    assert f"controller.type: {ctype} needs as many task coordinates as joints" in text
    assert f"this robot has {n} joint" in text and "\n" not in text


def test_force_control_on_planar3_checks_its_robot():
    robot = rrarm.Robot.load("planar3")
    with pytest.raises(ValueError, match="phi_d: required on robot planar3"):
        ForceControl(k_e=1.0, K_D=np.eye(3), lam=np.eye(3), Gamma=np.eye(9), theta_hat0=np.zeros(9), wall_x=1.0,
                     model=robot)
