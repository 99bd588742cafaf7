"""Chains beyond the shipped ones, derived here into temporary folders and compared with Pinocchio:
a standard-DH table with a prismatic joint, a modified-DH one, and a URDF with joint axes along x,
y and an unaligned axis, a prismatic joint, a heavy link merged through a fixed joint, a side link
on a fixed joint, a link behind a movable branch off the chain (locked, its mass merged), and the tip
behind fixed joints."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml

import rrarm
from derive.cli import main
from tests.spatial import pin_models
from tests.spatial.test_vs_pinocchio import TOL, rel

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

DH = {
    "name": "scara_like", "kind": "spatial", "convention": "standard", "gravity": [0.0, -3.0, -9.0],
    "dh": [
        {"joint": "revolute", "a": 0.3, "alpha": "pi/2", "d": 0.2, "theta": 0.1, "mass": 2.0, "com": [-0.1, 0.02, 0.0],
         "inertia": [[0.02, 0.001, 0], [0.001, 0.03, 0.002], [0, 0.002, 0.025]], "friction": 0.3},
        {"joint": "prismatic", "a": 0.05, "alpha": "-pi/2", "d": 0.1, "theta": "pi/6", "mass": 1.0, "com": [0.0, 0.0, -0.1],
         "inertia": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.004]]},
        {"joint": "revolute", "a": 0.2, "alpha": 0.3, "d": 0.0, "mass": 0.5, "com": [-0.1, 0.0, 0.01],
         "inertia": [[0.001, 0, 0], [0, 0.004, 0], [0, 0, 0.004]], "friction": 0.1},
    ],
}

URDF = """<?xml version="1.0"?>
<robot name="Mixed-Axes">
  <link name="world"/>
  <link name="pedestal"><inertial><mass value="9"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="bolt" type="fixed"><parent link="world"/><child link="pedestal"/><origin xyz="0 0 0.3" rpy="0 0 0.4"/></joint>
  <link name="a"><inertial><origin xyz="0.1 0 0.05" rpy="0.2 0 0"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="pedestal"/><child link="a"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/><dynamics damping="0.4"/></joint>
  <link name="a_heavy"><inertial><origin xyz="0 0.05 0" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="a"/><child link="a_heavy"/><origin xyz="0 0.2 0" rpy="0.1 0.2 0.3"/></joint>
  <link name="a_side"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="side" type="fixed"><parent link="a"/><child link="a_side"/><origin xyz="0.05 0 0.1" rpy="0 0 0"/></joint>
  <link name="b"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.004"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="a_heavy"/><child link="b"/><origin xyz="0 0.1 0" rpy="0 0.5 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="c"><inertial><origin xyz="0.1 0.02 0" rpy="0 0 0.3"/><mass value="0.7"/>
    <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/><origin xyz="0 0 0.2" rpy="0.3 0 0"/>
    <axis xyz="0.6 0 0.8"/><dynamics damping="0.05"/></joint>
  <link name="branch"><inertial><mass value="3"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="unused" type="revolute"><parent link="b"/><child link="branch"/><origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="flange"><inertial><mass value="0.2"/><origin xyz="0 0 0.01" rpy="0 0 0"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="c"/><child link="flange"/><origin xyz="0.25 0 0" rpy="0 0.3 0"/></joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed"><parent link="flange"/><child link="tcp"/><origin xyz="0 0 0.05" rpy="0.1 0 0"/></joint>
</robot>
"""


def derived(tmp_path, path, *extra):
    out = tmp_path / "robot"
    assert main([str(path), *extra, "--out", str(out)]) == 0
    return rrarm.Robot.load(out)


def compare(robot, model, tip, configuration=lambda q: q):
    data = model.createData()
    rng = np.random.default_rng(4)
    n = robot.n
    D = robot.D
    for _ in range(6):
        qr, qd, qdd, tau = rng.uniform(-1.5, 1.5, (4, n))
        q = configuration(qr)
        M = pin.crba(model, data, q)
        assert rel(robot.H(qr), np.triu(M) + np.triu(M, 1).T) < TOL
        g = pin.computeGeneralizedGravity(model, data, q)
        assert rel(robot.G(qr), g) < TOL
        assert rel(robot.C(qr, qd) @ qd, pin.nonLinearEffects(model, data, q, qd) - g) < TOL
        assert rel(robot.inverse_dynamics(qr, qd, qdd), pin.rnea(model, data, q, qd, qdd) + D @ qd) < TOL
        assert rel(robot.forward_dynamics(qr, qd, tau), pin.aba(model, data, q, qd, tau - D @ qd)) < TOL
        pin.framesForwardKinematics(model, data, q)
        assert rel(robot.pose(qr), data.oMf[tip].homogeneous) < TOL
        pin.computeJointJacobians(model, data, q)
        assert rel(robot.J(qr), pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)) < TOL
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        assert rel(robot.Jdot(qr, qd), pin.getFrameJacobianTimeVariation(model, data, tip, pin.LOCAL_WORLD_ALIGNED)) < TOL


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_dh_with_a_prismatic_joint(convention, tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump({**DH, "convention": convention}))
    robot = derived(tmp_path, path)
    assert robot.joint_types == ("revolute", "prismatic", "revolute")
    model, tip = pin_models.dh_model(path, pin_models.link_parameters(path))
    compare(robot, model, tip)


def test_urdf_with_merged_links_and_general_axes(tmp_path):
    path = tmp_path / "mixed.urdf"
    path.write_text(URDF)
    robot = derived(tmp_path, path, "--tip", "tcp")
    assert robot.name == "mixed_axes" and robot.joint_types == ("revolute", "prismatic", "revolute")
    full = pin.buildModelFromUrdf(str(path))
    # The chain to the tip: the unused branch's joint locked at 0, its link's 3 kg merged into b.
    branch = full.getJointId("unused")
    model = pin.buildReducedModel(full, [branch], pin.neutral(full))
    tip = model.getFrameId("tcp")

    def configuration(q):
        out = []
        for i in range(1, model.njoints):
            out += [np.cos(q[i - 1]), np.sin(q[i - 1])] if model.joints[i].nq == 2 else [q[i - 1]]
        return np.array(out)

    compare(robot, model, tip, configuration)
