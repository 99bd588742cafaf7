"""URDF files (read with yourdfpy) as a spatial serial chain: the joints from the root link to a
named tip link (docs/spatial.md).

- revolute, continuous: M = rotation about the joint's axis; prismatic: translation along it;
- fixed joints are merged: the child's inertia joins its parent's body (parallel-axis theorem), the
  fixed transforms fold into the next movable joint's A, and links fixed to the root never move
  (they are dropped);
- links hanging off the chain by fixed joints are part of their parent's body; branches behind
  movable joints that are not on the path to the tip are not part of the serial chain (ignored);
- the tip: when the tip link sits behind fixed joints, the last body is re-expressed in the tip
  link's frame, so the tip is always the origin of L_n;
- refused (one line 'FILE: field: reason', derive exit 2): a floating, planar or mimic joint on the
  path, a missing tip link, a movable link of zero mass, an inertia that is not symmetric positive
  definite or breaks the triangle inequality.

Defaults of the parameters: the file's masses, centres of mass, inertias (rotated into the link
frame) and <dynamics damping> (viscous friction); gravity (0, 0, -9.81).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .model import Body, Joint, SpatialRobot, inertia_problem, snap

MOVABLE = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}


def _fail(source, field, reason):
    from ..description import DescriptionError
    raise DescriptionError(f"{source}: {field}: {reason}")


def _body(source, link) -> Body:
    """A link's own inertial parameters in its frame."""
    inertial = link.inertial
    if inertial is None or not inertial.mass:
        return Body(0.0, np.zeros(3), np.zeros((3, 3)))
    T = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
    I = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
    if inertial.mass < 0:
        _fail(source, f"link {link.name}.inertial.mass", f"must be non-negative, got {inertial.mass}")
    problem = inertia_problem(I)
    if problem:
        _fail(source, f"link {link.name}.inertial.inertia", problem)
    R = T[:3, :3]
    return Body(float(inertial.mass), T[:3, 3].copy(), R @ I @ R.T)


def _name(urdf_name: str) -> str:
    name = re.sub(r"[^a-z0-9_]", "_", (urdf_name or "robot").lower())
    return (name if name[:1].isalpha() else f"r_{name}")[:32]


def load_urdf(path, tip: str | None) -> SpatialRobot:
    path = Path(path)
    source = str(path)
    try:
        import yourdfpy
    except ImportError:
        _fail(source, "urdf", "reading URDF needs yourdfpy: pip install -e '.[derive]'")
    if tip is None:
        _fail(source, "--tip", "name the chain's tip link (rrarm-derive ROBOT.urdf --tip LINK)")
    import xml.etree.ElementTree as ET
    try:
        ET.parse(str(path))                   # yourdfpy recovers from broken XML; a description must not
    except ET.ParseError as exc:
        _fail(source, "urdf", f"not well-formed XML: {exc}")
    except OSError as exc:
        _fail(source, "urdf", f"cannot read: {exc.strerror}")
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, build_collision_scene_graph=False,
                                  load_meshes=False, load_collision_meshes=False)
    except Exception as exc:       # yourdfpy raises lxml, value and its own errors alike
        _fail(source, "urdf", f"not a readable URDF: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
    robot = urdf.robot
    links = {link.name: link for link in robot.links}
    if tip not in links:
        _fail(source, "--tip", f"no link {tip!r} (links: {', '.join(sorted(links))})")
    parent_joint = {j.child: j for j in robot.joints}
    children: dict[str, list] = {}
    for j in robot.joints:
        children.setdefault(j.parent, []).append(j)

    # The path root -> tip, as joints.
    path_joints, link = [], tip
    while link in parent_joint:
        j = parent_joint[link]
        path_joints.append(j)
        link = j.parent
        if len(path_joints) > len(robot.joints):
            _fail(source, "urdf", "the joints form a loop")
    path_joints.reverse()
    for j in path_joints:
        if j.mimic is not None:
            _fail(source, f"joint {j.name}", "mimic joints are not supported (the chain's joints are independent)")
        if j.type not in MOVABLE and j.type != "fixed":
            _fail(source, f"joint {j.name}.type", f"{j.type!r} is not supported (revolute, continuous, prismatic, fixed)")

    def origin(j):
        return np.eye(4) if j.origin is None else np.asarray(j.origin, float)

    def rigid(link_name):
        """The body of link_name with every link fixed to it (not following the path's movable
        joints), in link_name's frame; and each fixed-reachable link's transform."""
        body, frames, stack = _body(source, links[link_name]), {link_name: np.eye(4)}, [link_name]
        while stack:
            current = stack.pop()
            for j in children.get(current, []):
                if j.type != "fixed":
                    continue
                T = frames[current] @ origin(j)
                frames[j.child] = T
                body = body + _body(source, links[j.child]).moved(np.linalg.inv(T))
                stack.append(j.child)
        return body, frames

    movable = [j for j in path_joints if j.type in MOVABLE]
    if not movable:
        _fail(source, "--tip", f"no revolute, continuous or prismatic joint between the root and {tip!r}")
    joints, bodies, friction = [], [], []
    frame_link = path_joints[0].parent          # the frame L_{i-1} is this link's frame
    _, frames = rigid(frame_link)
    for k, j in enumerate(movable):
        if j.parent not in frames:
            _fail(source, f"joint {j.name}", "is not on the fixed subtree of the previous movable link")
        A = snap(frames[j.parent] @ origin(j))
        axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, float)
        if np.linalg.norm(axis) == 0:
            _fail(source, f"joint {j.name}.axis", "must not be zero")
        body, frames = rigid(j.child)
        B = np.eye(4)
        if k == len(movable) - 1 and tip != j.child:
            B = snap(frames[tip])             # L_n is the tip link's frame
            body = body.moved(B)
        if body.mass <= 0:
            _fail(source, f"link {j.child}.inertial.mass", "a moving link needs a positive mass")
        problem = inertia_problem(body.inertia)
        if problem:
            _fail(source, f"link {j.child}.inertial.inertia", problem)
        damping = j.dynamics.damping if j.dynamics is not None and j.dynamics.damping is not None else 0.0
        try:
            damping = float(damping)            # yourdfpy keeps the attribute's text
        except ValueError:
            _fail(source, f"joint {j.name}.dynamics.damping", f"must be a number, got {damping!r}")
        if damping < 0:
            _fail(source, f"joint {j.name}.dynamics.damping", f"must be non-negative, got {damping}")
        joints.append(Joint(MOVABLE[j.type], A, axis / np.linalg.norm(axis), B))
        bodies.append(body)
        friction.append(float(damping))
        frame_link = j.child
    return SpatialRobot(_name(robot.name), f"{robot.name} (URDF {path.name}, tip {tip})", tuple(joints),
                        tuple(bodies), tuple(friction), np.array([0.0, 0.0, -9.81]), "urdf")
