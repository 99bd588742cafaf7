"""Every fixed-base arm of the example-robot-data package that a user would pick, derived as it is
published (sensor frames, rods with a zero principal moment, antennas, other arms, heads and
fingers included) and compared with Pinocchio's model of the same file.

Each chain is the URDF's root -> the tip link; every other movable joint is locked (at 0, or at the
value the case gives) and its subtree's inertia merged into the chain body it hangs from.  The
reference is Pinocchio's reduced model of the same file with the same joints locked at the same
values: pin.buildReducedModel(pin.buildModelFromUrdf(file), locked joint ids, q with those values).
Compared at random states, within 1e-10 relative: H (crba), G, C qd (nle - G), inverse dynamics
(rnea + D qd, D = Pinocchio's own model.damping), forward dynamics (aba), the tip pose and J
(LOCAL_WORLD_ALIGNED).  Each chain is derived once (module fixture) and evaluated through CasADi's
own evaluation of the derived Functions: nothing is compiled (~1 min for the whole module, most
of it the derivations).
"""
from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from derive.description import load_description  # noqa: E402
from derive.spatial.pipeline import SpatialDerivation  # noqa: E402
from tests.spatial.test_vs_pinocchio import TOL, rel  # noqa: E402


def robots_folder() -> Path:
    """Where example-robot-data installs its URDFs (it ships them as data, not as a module)."""
    dist = importlib.metadata.distribution("example-robot-data")
    urdf = next(f for f in dist.files if str(f).endswith("panda_description/urdf/panda.urdf"))
    return Path(dist.locate_file(urdf)).parents[2]


# (URDF below robots/, tip link, locked joints given a value; every other off-chain joint is held at 0)
CASES = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", {"panda_finger_joint1": 0.02}),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", {}),
    "z1": ("z1_description/urdf/z1.urdf", "link06", {}),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef", {}),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "tool0", {}),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0", {}),
    "baxter_left": ("baxter_description/urdf/baxter.urdf", "left_gripper", {"right_s1": -0.5, "right_e1": 1.2}),
    "talos_left_arm": ("talos_data/robots/talos_reduced.urdf", "gripper_left_base_link",
                       {"torso_1_joint": 0.0, "torso_2_joint": 0.1}),
    "talos_right_arm": ("talos_data/robots/talos_full_v2.urdf", "arm_right_7_link",
                        {"torso_1_joint": 0.2, "torso_2_joint": 0.0, "arm_left_4_joint": -1.0}),
    "tiago": ("tiago_description/robots/tiago.urdf", "arm_tool_link", {"head_2_joint": 0.3}),
    "pr2_right_arm": ("pr2_description/urdf/pr2.urdf", "r_gripper_tool_frame",
                      {"l_elbow_flex_joint": -1.0, "head_pan_joint": 0.4}),
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", "finger_tip_link", {}),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", "link2", {}),
}


@pytest.fixture(scope="module")
def derived():
    """name -> (robot, its Functions by short name), each chain derived once."""
    out = {}
    for name, (rel_path, tip, lock) in CASES.items():
        robot = load_description(robots_folder() / rel_path, tip=tip, lock=lock)
        der = SpatialDerivation(robot)
        out[name] = robot, {f.name().removeprefix(der.prefix): f for f in der.functions()}
    return out


def reduced_model(path: Path, chain: list[str], lock: dict):
    """Pinocchio's model of the chain: every joint of the file that is not on it locked."""
    full = pin.buildModelFromUrdf(str(path))
    q = pin.neutral(full)
    locked = []
    for jid in range(1, full.njoints):
        name = full.names[jid]
        if name in chain:
            continue
        locked.append(jid)
        value, idx, nq = lock.get(name, 0.0), full.joints[jid].idx_q, full.joints[jid].nq
        if nq == 2:                                   # continuous: (cos, sin)
            q[idx:idx + 2] = np.cos(value), np.sin(value)
        elif nq == 1:
            q[idx] = value
    return pin.buildReducedModel(full, locked, q)


def configuration(model, q):
    out = []
    for i in range(1, model.njoints):
        out += [np.cos(q[i - 1]), np.sin(q[i - 1])] if model.joints[i].nq == 2 else [q[i - 1]]
    return np.array(out)


def evaluate(f, *args):
    return np.array(f(*args))


@pytest.mark.parametrize("name", sorted(CASES))
def test_matches_pinocchios_reduced_model(derived, name):
    rel_path, tip, lock = CASES[name]
    robot, f = derived[name]
    model = reduced_model(robots_folder() / rel_path, robot.urdf["joints"], lock)
    assert model.nv == robot.n and [model.names[i] for i in range(1, model.njoints)] == robot.urdf["joints"]
    data = model.createData()
    frame = model.getFrameId(tip)
    p = np.array(list(robot.defaults().values()))
    damping = np.asarray(model.damping)
    # The URDF's <dynamics friction> is rrarm's Coulomb friction Fc tanh(qd / eps) (docs/robots.md,
    # "Joint terms"); Pinocchio reads the same attribute into model.friction and applies none of it.
    coulomb, eps = np.asarray(model.friction), robot.defaults().get("eps", 1.0)
    rng = np.random.default_rng(11)
    for _ in range(4):
        q, qd, qdd, tau = rng.uniform(-1.2, 1.2, (4, robot.n))
        qp = configuration(model, q)
        M = pin.crba(model, data, qp)
        assert rel(evaluate(f["H"], q, p), np.triu(M) + np.triu(M, 1).T) < TOL
        g = pin.computeGeneralizedGravity(model, data, qp)
        assert rel(evaluate(f["G"], q, p).ravel(), g) < TOL
        assert rel(evaluate(f["C"], q, qd, p) @ qd, pin.nonLinearEffects(model, data, qp, qd) - g) < TOL
        assert rel(evaluate(f["inverse_dynamics"], q, qd, qdd, p).ravel(),
                   pin.rnea(model, data, qp, qd, qdd) + damping * qd + coulomb * np.tanh(qd / eps)) < TOL
        assert rel(evaluate(f["forward_dynamics"], q, qd, tau, p).ravel(),
                   pin.aba(model, data, qp, qd, tau - damping * qd - coulomb * np.tanh(qd / eps))) < TOL
        pin.framesForwardKinematics(model, data, qp)
        assert rel(evaluate(f["pose"], q, p), data.oMf[frame].homogeneous) < TOL
        pin.computeJointJacobians(model, data, qp)
        assert rel(evaluate(f["J"], q, p), pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)) < TOL


def test_the_pr2_arm_carries_the_other_arm_and_the_head(derived):
    """The mass behind the joints that leave the PR2's right-arm chain (its torso lift carries the
    left arm, the head, the tilting laser; its gripper the fingers), summed over Pinocchio's full
    model, is what the derivation merged: 45.9 kg, 451 N of the 1204 N of gravity on the torso lift
    (docs/spatial.md)."""
    rel_path, tip, lock = CASES["pr2_right_arm"]
    robot, f = derived["pr2_right_arm"]
    full = pin.buildModelFromUrdf(str(robots_folder() / rel_path))
    chain = [full.getJointId(name) for name in robot.urdf["joints"]]
    leaving = [j for j in range(1, full.njoints) if j not in chain and full.parents[j] in chain]
    behind = sum(full.inertias[k].mass for j in leaving for k in full.subtrees[j])
    assert {full.names[j] for j in leaving} >= {"head_pan_joint", "l_shoulder_pan_joint"}
    assert robot.urdf["locked_mass_merged"] == pytest.approx(behind, rel=1e-12)
    G = evaluate(f["G"], np.zeros(robot.n), np.array(list(robot.defaults().values()))).ravel()
    assert round(G[0]) == 1204 and round(behind * 9.81) == 451


def test_the_yaml_beside_a_urdf_in_docs_spatial_md(tmp_path):
    """docs/spatial.md's example file, beside a copy of example-robot-data's pr2.urdf, is the PR2's
    right arm with the locks it names, and rrarm-derive's line for it is the one the doc quotes."""
    import shutil
    text = (Path(__file__).resolve().parents[2] / "docs" / "spatial.md").read_text()
    block = text.split("# pr2_right_arm.yaml, beside pr2.urdf\n", 1)[1].split("```", 1)[0]
    shutil.copy(robots_folder() / "pr2_description/urdf/pr2.urdf", tmp_path / "pr2.urdf")
    (tmp_path / "pr2_right_arm.yaml").write_text(block)
    robot = load_description(tmp_path / "pr2_right_arm.yaml")
    assert robot.name == "pr2_right_arm" and robot.n == 8 and robot.title == "PR2, right arm"
    assert robot.urdf["locked"]["l_elbow_flex_joint"] == -1.0 and robot.urdf["locked"]["head_pan_joint"] == 0.4
    quoted = "locked 22 joints (head_pan_joint=0.4,"
    tail = "45.9441 kg behind them merged into the moving links, 0 kg on the fixed base"
    assert robot.notice.startswith(quoted) and robot.notice.endswith(tail)
    flat = text.replace("\n  ", " ")
    assert f"`{quoted} ...): {tail}`" in flat
