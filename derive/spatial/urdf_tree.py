"""A URDF file as a checked kinematic tree (the links' own inertial parameters, the joints), read
with yourdfpy; derive/spatial/urdf.py takes a serial chain out of it.

The file is read with a bound (derive.inputs.read_text: a regular file of at most
rrfiles.yaml12.MAX_FILE_BYTES), must be well-formed XML without a document type declaration
(URDF has no use for one, and its entities are how an "XML bomb" expands a small file into
gigabytes), and is then handed to yourdfpy, whose own parser would silently recover from broken
XML.  Refused here, with one line 'FILE: field: reason': a link or joint name given twice, a joint
whose parent or child link does not exist, a link that is the child of two joints (a closed
kinematic loop: URDF describes trees), a joint type URDF does not have.  Numbers are checked by
the chain where they are used (urdf.py), so a broken link that the chain never uses does not
block a robot.
"""
from __future__ import annotations

import io
import logging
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
    """Well-formed XML without a document type declaration, checked by expat before lxml (in
    yourdfpy) sees it."""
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
    try:
        import yourdfpy
    except ImportError:
        fail(source, "urdf", "reading URDF needs yourdfpy: pip install -e '.[derive]'")
    text = read_text(path, "URDF file")
    _well_formed(text, source)
    log = logging.getLogger("yourdfpy.urdf")
    disabled, log.disabled = log.disabled, True        # it logs its parse errors on stderr as well
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(text.encode("utf-8")), build_scene_graph=False,
                                  build_collision_scene_graph=False, load_meshes=False, load_collision_meshes=False)
    except DescriptionError:
        raise
    except Exception as exc:       # yourdfpy raises lxml, value and its own errors alike
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        fail(source, "urdf", f"not a readable URDF: {first}")
    finally:
        log.disabled = disabled
    robot = urdf.robot
    links: dict[str, Link] = {}
    for link in robot.links:
        if link.name in links:
            fail(source, f"link {link.name}", "is defined twice")
        links[link.name] = _link(source, link)
    joints: dict[str, UrdfJoint] = {}
    parent_joint: dict[str, UrdfJoint] = {}
    children: dict[str, list] = {}
    for j in robot.joints:
        if j.name in joints:
            fail(source, f"joint {j.name}", "is defined twice")
        if j.type not in JOINT_TYPES:
            fail(source, f"joint {j.name}.type", f"{shown(j.type)} is not a URDF joint type ({', '.join(JOINT_TYPES)})")
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                fail(source, f"joint {j.name}.{role}", f"no link {shown(link)}")
        joint = _joint(source, j)
        if j.child in parent_joint:
            fail(source, f"link {j.child}", f"is the child of two joints, {parent_joint[j.child].name} and {j.name}: "
                                           "a closed kinematic loop (URDF describes trees; rrarm-derive takes serial "
                                           "chains)")
        joints[j.name] = parent_joint[j.child] = joint
        children.setdefault(j.parent, []).append(joint)
    return UrdfTree(robot.name or "", links, joints, parent_joint, children, text)


def _array(source, field, value, shape) -> np.ndarray:
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(source, field, f"must be numbers, got {shown(value)}")
    if out.shape != shape:
        fail(source, field, f"must have {shape[0]} numbers" if len(shape) == 1 else "is not a transform")
    return out


def _link(source, link) -> Link:
    inertial = link.inertial
    if inertial is None:
        return Link(link.name, 0.0, np.eye(4), np.zeros((3, 3)))
    try:
        mass = float(inertial.mass or 0.0)
    except (TypeError, ValueError):
        fail(source, f"link {link.name}.inertial.mass", f"must be a number, got {shown(inertial.mass)}")
    origin = np.eye(4) if inertial.origin is None else _array(source, f"link {link.name}.inertial.origin",
                                                              inertial.origin, (4, 4))
    inertia = np.zeros((3, 3)) if inertial.inertia is None else _array(source, f"link {link.name}.inertial.inertia",
                                                                       inertial.inertia, (3, 3))
    return Link(link.name, mass, origin, inertia)


def _joint(source, j) -> UrdfJoint:
    origin = np.eye(4) if j.origin is None else _array(source, f"joint {j.name}.origin", j.origin, (4, 4))
    axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else _array(source, f"joint {j.name}.axis", j.axis, (3,))
    damping = j.dynamics.damping if j.dynamics is not None else None
    friction = j.dynamics.friction if j.dynamics is not None else None
    return UrdfJoint(j.name, j.type, j.parent, j.child, origin, axis, damping, j.mimic is not None, friction)
