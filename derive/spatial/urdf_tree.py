"""A URDF file as a checked kinematic tree (the links' own inertial parameters, the joints);
derive/spatial/urdf.py takes a serial chain out of it.

The file is read with a bound (derive.inputs.read_text: a regular file of at most
rrfiles.yaml12.MAX_FILE_BYTES), must be well-formed XML without a document type declaration
(URDF has no use for one, and its entities are how an "XML bomb" expands a small file into
gigabytes), and its elements are read with the standard library's ElementTree by the rules of
urdfdom, the parser Pinocchio and ROS use (http://wiki.ros.org/urdf/XML): an absent <origin> is
the identity, an absent xyz or rpy is zeros, rpy is the fixed-axis roll-pitch-yaw R = Rz(y)
Ry(p) Rx(r); an absent <axis> is (1, 0, 0); an <inertial> needs its <mass value> and all six
<inertia> attributes (a reader that filled in a missing ixx would give the link a made-up
inertia).  Refused here, with one line 'FILE: field: reason': a root that is not <robot>, a
link or joint without a name or given twice, a joint without its <parent link> or <child link>,
whose parent or child link does not exist, a link that is the child of two joints (a closed
kinematic loop: URDF describes trees), a joint type URDF does not have, a vector with the wrong
count of numbers or a text that is not a number.  Whether the numbers are finite and physical is
checked by the chain where they are used (urdf.py), so a broken link that the chain never uses
does not block a robot.
"""
from __future__ import annotations

from xml.etree import ElementTree
from xml.parsers import expat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..inputs import DescriptionError, fail, read_text, shown

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


@dataclass(frozen=True)
class Link:
    name: str
    mass: float               # 0 without <inertial>
    origin: np.ndarray        # 4x4, the inertial frame in the link frame
    inertia: np.ndarray       # 3x3 about the centre of mass, axes of the inertial frame


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray        # 4x4, the joint frame in the parent link's frame
    axis: np.ndarray          # (3,), in the joint frame
    damping: object           # the <dynamics damping> text or number, None when absent
    mimic: bool
    friction: object = None   # the <dynamics friction> (Coulomb) text or number, None when absent


@dataclass(frozen=True)
class UrdfTree:
    name: str                              # the <robot name>
    links: dict                            # name -> Link
    joints: dict                           # name -> UrdfJoint
    parent_joint: dict                     # link name -> the joint whose child it is
    children: dict                         # link name -> [UrdfJoint] whose parent it is
    text: str                              # the file as read

    def root_of(self, link: str, source) -> tuple[str, list]:
        """(root link, the joints from the root down to ``link``)."""
        path, seen = [], {link}
        while link in self.parent_joint:
            joint = self.parent_joint[link]
            path.append(joint)
            link = joint.parent
            if link in seen:
                fail(source, f"joint {joint.name}", f"the joints form a loop through link {link!r}")
            seen.add(link)
        return link, path[::-1]


class _Doctype(Exception):
    pass


def _doctype(*args):
    raise _Doctype()


def _well_formed(text: str, source) -> None:
    """Well-formed XML without a document type declaration, checked by expat before ElementTree
    builds the tree (no entity is declared or expanded)."""
    parser = expat.ParserCreate()
    parser.StartDoctypeDeclHandler = _doctype        # called before any entity is declared or expanded
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        fail(source, "urdf", f"not well-formed XML: {expat.ErrorString(exc.code)}: line {exc.lineno}, "
                             f"column {exc.offset}")
    except _Doctype:
        fail(source, "urdf", "a document type declaration (<!DOCTYPE ...>) is not part of URDF")


def read_tree(path: Path) -> UrdfTree:
    source = str(path)
    text = read_text(path, "URDF file")
    _well_formed(text, source)
    root = ElementTree.fromstring(text)
    if root.tag != "robot":
        fail(source, "urdf", f"the root element is <{root.tag}>, not <robot>")
    links: dict[str, Link] = {}
    for element in root.findall("link"):
        name = _name(source, element, "link")
        if name in links:
            fail(source, f"link {name}", "is defined twice")
        links[name] = _link(source, name, element.find("inertial"))
    joints: dict[str, UrdfJoint] = {}
    parent_joint: dict[str, UrdfJoint] = {}
    children: dict[str, list] = {}
    for element in root.findall("joint"):
        joint = _joint(source, element)
        if joint.name in joints:
            fail(source, f"joint {joint.name}", "is defined twice")
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                fail(source, f"joint {joint.name}.{role}", f"no link {shown(link)}")
        if joint.child in parent_joint:
            fail(source, f"link {joint.child}", f"is the child of two joints, {parent_joint[joint.child].name} and "
                                               f"{joint.name}: a closed kinematic loop (URDF describes trees; "
                                               "rrarm-derive takes serial chains)")
        joints[joint.name] = parent_joint[joint.child] = joint
        children.setdefault(joint.parent, []).append(joint)
    return UrdfTree(root.get("name") or "", links, joints, parent_joint, children, text)


def _name(source, element, kind: str) -> str:
    name = element.get("name")
    if not name:
        fail(source, kind, f"a <{kind}> without a name")
    return name


def _numbers(source, field, text: str, count: int) -> np.ndarray:
    """``count`` numbers separated by white space, as URDF writes vectors."""
    words = text.split()
    if len(words) != count:
        fail(source, field, f"must have {count} numbers, got {shown(text)}")
    try:
        return np.array([float(w) for w in words])
    except ValueError:
        fail(source, field, f"must be numbers, got {shown(text)}")


def _number(source, field, text) -> float:
    if text is None:
        fail(source, field, "is missing")
    return float(_numbers(source, field, text, 1)[0])


def _origin(source, field, element) -> np.ndarray:
    """The 4x4 transform of an <origin xyz rpy>: translation, then R = Rz(yaw) Ry(pitch) Rx(roll)."""
    T = np.eye(4)
    if element is None:
        return T
    T[:3, 3] = _numbers(source, f"{field}.xyz", element.get("xyz", "0 0 0"), 3)
    roll, pitch, yaw = _numbers(source, f"{field}.rpy", element.get("rpy", "0 0 0"), 3)
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    return T


def _link(source, name: str, inertial) -> Link:
    if inertial is None:
        return Link(name, 0.0, np.eye(4), np.zeros((3, 3)))
    field = f"link {name}.inertial"
    mass = inertial.find("mass")
    if mass is None:
        fail(source, f"{field}.mass", "is missing (an <inertial> needs its <mass value>)")
    inertia = inertial.find("inertia")
    if inertia is None:
        fail(source, f"{field}.inertia", "is missing (an <inertial> needs its <inertia>)")
    I = {k: _number(source, f"{field}.inertia.{k}", inertia.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    matrix = np.array([[I["ixx"], I["ixy"], I["ixz"]],
                       [I["ixy"], I["iyy"], I["iyz"]],
                       [I["ixz"], I["iyz"], I["izz"]]])
    return Link(name, _number(source, f"{field}.mass.value", mass.get("value")),
                _origin(source, f"{field}.origin", inertial.find("origin")), matrix)


def _joint(source, element) -> UrdfJoint:
    name = _name(source, element, "joint")
    kind = element.get("type")
    if kind not in JOINT_TYPES:
        fail(source, f"joint {name}.type", f"{shown(kind)} is not a URDF joint type ({', '.join(JOINT_TYPES)})")
    ends = []
    for role in ("parent", "child"):
        end = element.find(role)
        if end is None or not end.get("link"):
            fail(source, f"joint {name}.{role}", f"is missing (a <{role} link=...>)")
        ends.append(end.get("link"))
    axis = element.find("axis")
    axis = np.array([1.0, 0.0, 0.0]) if axis is None else _numbers(source, f"joint {name}.axis.xyz",
                                                                   axis.get("xyz", "1 0 0"), 3)
    dynamics = element.find("dynamics")
    damping = None if dynamics is None else dynamics.get("damping")
    friction = None if dynamics is None else dynamics.get("friction")
    return UrdfJoint(name, kind, ends[0], ends[1], _origin(source, f"joint {name}.origin", element.find("origin")),
                     axis, damping, element.find("mimic") is not None, friction)
