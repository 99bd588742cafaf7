"""Pinocchio models of the spatial robots, built here by hand from the description files (the DH
table read as plain YAML; the URDF through pin.buildModelFromUrdf), never from derive/'s chain.

    standard DH: joint i sits in DH frame i-1 and turns about its z; link i's frame (where the
                 file gives c_i and I_i) is  Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)  of the joint frame;
    modified DH: joint i's frame is DH frame i, placed at Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)
                 of frame i-1; link i's frame is the joint frame.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import yaml

INERTIA = ("xx", "xy", "xz", "yy", "yz", "zz")


def angle(v) -> float:
    if isinstance(v, str):
        m = re.fullmatch(r"(-)?(?:(\d+)\*)?pi(?:/(\d+))?", v.replace(" ", ""))
        k = float(m.group(2) or 1) / float(m.group(3) or 1) * math.pi
        return -k if m.group(1) else k
    return float(v)


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return pin.SE3(np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), np.zeros(3))


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return pin.SE3(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), np.zeros(3))


def Tr(x=0.0, y=0.0, z=0.0):
    return pin.SE3(np.eye(3), np.array([x, y, z], float))


def link_parameters(path) -> dict:
    """The DH file's physical parameters by the runtime's names (m_i, cx_i.., Ixx_i.., d_i)."""
    rows = yaml.safe_load(open(path))["dh"]
    out = {}
    for i, r in enumerate(rows, start=1):
        out[f"m{i}"] = float(r["mass"])
        out.update({f"c{a}{i}": float(v) for a, v in zip("xyz", r["com"])})
        I = np.array(r["inertia"], float)
        out.update({f"I{k}{i}": float(I["xyz".index(k[0]), "xyz".index(k[1])]) for k in INERTIA})
        out[f"d{i}"] = float(r.get("friction", 0.0))
    return out


def _inertia(params: dict, i: int) -> pin.Inertia:
    I = np.empty((3, 3))
    for k in INERTIA:
        a, b = "xyz".index(k[0]), "xyz".index(k[1])
        I[a, b] = I[b, a] = params[f"I{k}{i}"]
    return pin.Inertia(params[f"m{i}"], np.array([params[f"c{a}{i}"] for a in "xyz"]), I)


def dh_model(path, params: dict) -> tuple[pin.Model, int]:
    """(model, tip frame id) for the DH file at the physical parameters ``params`` (by name)."""
    desc = yaml.safe_load(open(path))
    rows, modified = desc["dh"], desc["convention"] == "modified"
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, r in enumerate(rows, start=1):
        a, alpha, d, theta = float(r.get("a", 0)), angle(r.get("alpha", 0)), float(r.get("d", 0)), angle(r.get("theta", 0))
        prismatic = r.get("joint", "revolute") == "prismatic"
        joint = pin.JointModelPZ() if prismatic else pin.JointModelRZ()
        if modified:
            place = placement * Rx(alpha) * Tr(x=a) * Rz(theta) * Tr(z=d)
            link = pin.SE3.Identity()
        else:
            place = placement
            link = Rz(theta) * Tr(z=d) * Tr(x=a) * Rx(alpha)
        jid = model.addJoint(parent, joint, place, f"joint{i}")
        model.appendBodyToJoint(jid, link.act(_inertia(params, i)), pin.SE3.Identity())
        parent, placement = jid, link
    tip = model.addFrame(pin.Frame("tip", parent, 0, placement, pin.FrameType.OP_FRAME))
    model.gravity.linear = np.array(desc.get("gravity", [0, 0, -9.81]), float)
    return model, tip


def urdf_model(path, tip_link: str) -> tuple[pin.Model, int]:
    model = pin.buildModelFromUrdf(str(path))
    return model, model.getFrameId(tip_link)
