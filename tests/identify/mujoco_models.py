"""MuJoCo models of the arms whose torques the identification tests measure -- an engine that is
not rrarm: the panda of example-robot-data loaded from its URDF by MuJoCo's own parser, and the
PUMA 560 built with mujoco.MjSpec from the modified DH table of robots/puma560.yaml (read as plain
YAML here, never through derive/).  Torques by mj_inverse (qpos, qvel, qacc set: qfrc_inverse,
which includes the joint damping and armature)."""
from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import yaml

from tests.spatial.pin_models import angle          # the DH table's angles ('pi/2')

ROOT = Path(__file__).resolve().parents[2]
PANDA_TIP = "panda_hand"


def panda_source() -> Path:
    share = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    path = share / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / "panda_description" / "urdf" / "panda.urdf"
    assert path.is_file(), f"example-robot-data's panda is not installed ({path})"
    return path


def panda_urdf(out: Path) -> Path:
    """The panda's URDF without meshes, its two finger joints fixed (the chain root -> hand has 7
    joints; rrarm and MuJoCo then both carry the fingers as part of the hand), and MuJoCo's
    compiler told to keep every link a body of its own."""
    tree = ET.parse(panda_source())
    root = tree.getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for joint in root.iter("joint"):
        if "finger" in joint.get("name", ""):
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics", "mimic"):
                for el in joint.findall(tag):
                    joint.remove(el)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"discardvisual": "true", "fusestatic": "false", "balanceinertia": "false"})
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(out)
    return out


def panda_model(urdf: Path) -> mujoco.MjModel:
    model = mujoco.MjModel.from_xml_path(str(urdf))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT    # no joint-limit forces
    return model


def _quat_of(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def puma_model(damping=None, description: Path = ROOT / "robots" / "puma560.yaml", armature=None,
               frictionloss=None) -> mujoco.MjModel:
    """Modified DH: body i sits at Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i) of body i-1 and
    turns about its own z; its centre of mass and inertia (about the centre of mass, axes of frame
    i) are the table's.  damping, armature, frictionloss: per joint (default 0), set before the
    model is compiled (the frictionloss constraint's impedance uses the compiled inertia)."""
    data = yaml.safe_load(description.read_text())
    spec = mujoco.MjSpec()
    spec.option.gravity = data.get("gravity", [0, 0, -9.81])
    parent = spec.worldbody
    for i, row in enumerate(data["dh"]):
        al, a, th, d = angle(row["alpha"]), float(row["a"]), angle(row.get("theta", 0.0)), float(row["d"])
        ca_, sa = math.cos(al), math.sin(al)
        Rx = np.array([[1, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
        ct, st = math.cos(th), math.sin(th)
        Rz = np.array([[ct, -st, 0], [st, ct, 0], [0, 0, 1]])
        body = parent.add_body(name=f"link{i + 1}", pos=[a, 0, 0] + Rx @ (Rz @ [0, 0, d]), quat=_quat_of(Rx @ Rz))
        body.add_joint(name=f"joint{i + 1}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                       damping=0.0 if damping is None else float(damping[i]),
                       armature=0.0 if armature is None else float(armature[i]),
                       frictionloss=0.0 if frictionloss is None else float(frictionloss[i]))
        I = np.array(row["inertia"], float)
        body.mass = float(row["mass"])
        body.ipos = np.array(row["com"], float)
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        body.explicitinertial = True
        parent = body
    model = spec.compile()
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return model


def inverse_dynamics(model: mujoco.MjModel, Q, QD, QDD) -> np.ndarray:
    """tau : (N, nv) = mj_inverse at each state (the arm's joints are the model's first dofs; the
    rest, if any, held at rest)."""
    data = mujoco.MjData(model)
    N, n = Q.shape
    out = np.empty((N, n))
    for k in range(N):
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        data.qacc[:] = 0.0
        data.qpos[:n], data.qvel[:n], data.qacc[:n] = Q[k], QD[k], QDD[k]
        mujoco.mj_inverse(model, data)
        out[k] = data.qfrc_inverse[:n]
    return out
