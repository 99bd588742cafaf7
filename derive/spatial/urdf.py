"""A URDF file (derive/spatial/urdf_tree.py) as a spatial serial chain: the moving joints from the
root link to a named tip link, and every other part of the robot rigidly attached to them
(docs/spatial.md, "A URDF").

- revolute, continuous: M = rotation about the joint's axis; prismatic: translation along it;
- locked joints: every movable joint off the root-to-tip path (another arm, a head, fingers,
  wheels) is held at a value -- 0 unless ``lock`` gives one; floating and planar ones at their
  origin -- as Pinocchio's buildReducedModel does; ``lock`` may also hold joints on the path;
- bodies: each moving joint moves one rigid body, its child link with everything behind fixed and
  locked joints merged into it (parallel-axis theorem, derive/spatial/model.py::Body), so no mass
  is dropped; what hangs rigidly on the root never moves and is left out;
- only what the dynamics use is checked (a sensor frame of zero inertia, a thin rod with a zero
  principal moment or a broken antenna on the fixed base do not block a robot): each moving body
  must have a positive mass and a physical inertia (model.py::inertia_problem, tolerance
  INERTIA_TOL); a body that is not physical is refused naming the URDF links that make it; the
  numbers used (masses, inertias, origins, axes, the chain's damping) must be finite;
- the tip: when the tip link sits behind fixed or locked joints, the last body is re-expressed in
  the tip link's frame, so the tip is always the origin of L_n;
- refused (one line 'FILE: field: reason', exit 2): a floating, planar or mimic joint on the chain
  (unless locked), a missing tip link, no moving joint before the tip, more than
  derive.inputs.MAX_JOINTS moving joints, a locked joint that does not exist or is fixed.

Defaults of the parameters: the merged bodies' masses, centres of mass and inertias (in the link
frames), <dynamics damping> as viscous friction, <dynamics friction> as Coulomb friction F_c (in
its smooth form, derive/joints.py; declared when a joint of the chain has a non-zero one);
gravity (0, 0, -9.81).  Armature, gear ratios, offsets, Coulomb friction the URDF lacks and eps
come from the YAML beside the URDF (urdf_options.py, `joints:`), as ``joints`` and ``eps``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..inputs import check_joint_count, fail, identifier, number_problem, shown
from ..joints import DEFAULT_EPS, JointEntry, JointTerms
from .model import Body, Joint, SpatialRobot, axis_motion, inertia_problem, snap
from .urdf_tree import UrdfTree, read_tree

MOVABLE = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
LISTED = 6                  # merged links named in a refusal before "and N more"


@dataclass(frozen=True)
class Locks:
    """The locked joints and their values, and how much mass hangs behind them."""
    values: dict            # joint name -> value [rad or m], every locked joint
    moving_mass: float      # behind locked joints, merged into the moving bodies
    fixed_mass: float       # behind locked joints, on the fixed base (left out)

    def line(self) -> str:
        """The one line rrarm-derive prints (an empty string when nothing is locked)."""
        if not self.values:
            return ""
        names = ", ".join(f"{k}={v:g}" for k, v in self.values.items())
        one = len(self.values) == 1
        return (f"locked {len(self.values)} joint{'' if one else 's'} ({names}): {self.moving_mass:.6g} kg behind "
                f"{'it' if one else 'them'} merged into the moving links, {self.fixed_mass:.6g} kg on the fixed base")


def load_urdf(path, tip: str | None, lock: dict, options=None, name: str | None = None,
              title: str | None = None, joints: dict | None = None, eps: float | None = None) -> SpatialRobot:
    """The chain of the URDF at ``path`` from its root to ``tip``; ``lock`` maps joint names to
    values; ``name`` the robot (default: the URDF's <robot name> as a valid identifier,
    derive.inputs.identifier).  ``options``: the YAML file that gave tip, lock and name
    (urdf_options.py), which errors in those fields name; without it they are the command line's
    --tip and --lock.  Errors in the URDF's own content name the URDF.  ``joints`` (joint name ->
    derive.joints.JointEntry) and ``eps`` come from the options file (its `joints:` and
    `coulomb_eps:`)."""
    path = Path(path)
    source = str(path)
    given, tip_field, lock_field = (str(options), "tip", "lock") if options is not None else (source, "--tip", "--lock")
    tree = read_tree(path)
    if tip is None:
        fail(given, tip_field, "name the chain's tip link (rrarm-derive ROBOT.urdf --tip LINK)")
    if tip not in tree.links:
        fail(given, tip_field, f"no link {shown(tip)} in {path.name} (links: {_names(tree.links, 12)})")
    root, path_joints = tree.root_of(tip, source)
    for joint_name, value in lock.items():
        field = f"{lock_field}.{joint_name}" if options is not None else f"{lock_field} {joint_name}"
        if joint_name not in tree.joints:
            fail(given, field, f"no joint {shown(joint_name)} in {path.name}")
        kind = tree.joints[joint_name].type
        if kind not in MOVABLE:
            fail(given, field, f"is a {kind} joint; only revolute, continuous and prismatic joints take a value "
                               "(the others are locked at their origin)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            fail(given, field, f"must be a finite number, got {shown(value)}")
    for j in path_joints:
        if j.name in lock:
            continue
        if j.type not in MOVABLE and j.type != "fixed":
            fail(source, f"joint {j.name}.type", f"{j.type!r} is not supported on the chain (revolute, continuous, "
                                                 "prismatic, fixed)")
        if j.mimic and j.type in MOVABLE:
            fail(source, f"joint {j.name}", "mimic joints are not supported (the chain's joints are independent); "
                                            f"lock it ({lock_field} {j.name}=VALUE)")
    chain = [j for j in path_joints if j.type in MOVABLE and j.name not in lock]
    if not chain:
        fail(given, tip_field, f"no revolute, continuous or prismatic joint between the root and {tip!r}"
                               + (" that is not locked" if lock else ""))
    check_joint_count(len(chain), given, tip_field, f" between the root and {tip!r}: lock some "
                                                    f"({lock_field} JOINT=VALUE)")
    for joint_name in joints or {}:
        if joint_name not in {j.name for j in chain}:
            fail(given, f"joints.{joint_name}", f"no joint {shown(joint_name)} on the chain from {root!r} to {tip!r} "
                                                f"(its joints: {', '.join(j.name for j in chain)})")
    robot = _Assembly(tree, source, chain, lock).robot(root, tip, name, title, path.name)
    coulomb = [c for c in robot.terms.coulomb] if robot.terms.coulomb is not None else None
    entries = []
    for k, j in enumerate(chain):
        entry = (joints or {}).get(j.name) or JointEntry()
        if coulomb is not None and entry.coulomb is None:
            entry = entry.model_copy(update={"coulomb": coulomb[k]})
        entries.append(entry)
    terms = JointTerms.of(entries, len(chain), DEFAULT_EPS if eps is None else eps)
    if eps is not None and terms.coulomb is None:
        fail(given, "coulomb_eps", "no joint declares coulomb friction (joints: or the URDF's <dynamics friction>)")
    robot = replace(robot, terms=terms)
    if options is not None:                 # the YAML is the description; the URDF is written beside it
        robot = replace(robot, extra_files=(("description.urdf", tree.text.encode("utf-8")),))
    return robot


class _Assembly:
    """The rigid bodies between the chain's moving joints, and the transforms between them."""

    def __init__(self, tree: UrdfTree, source: str, chain: list, lock: dict):
        self.tree, self.source, self.lock = tree, source, lock
        self.moving = {j.name for j in chain}
        self.chain = chain
        self.locked: dict[str, float] = {}

    def transform(self, joint) -> np.ndarray:
        """The parent link's frame -> the child link's frame across a fixed or locked joint."""
        T = self._origin(joint)
        if joint.type == "fixed":
            return T
        value = float(self.lock.get(joint.name, 0.0))
        self.locked[joint.name] = value
        if joint.type in MOVABLE and value != 0.0:
            T = T @ axis_motion(MOVABLE[joint.type], self._axis(joint), value)
        return T

    def rigid(self, link: str) -> tuple[dict, float]:
        """Every link rigidly attached to ``link`` (across fixed and locked joints), with its
        transform from ``link``'s frame; and the mass of those behind locked joints."""
        frames, stack, behind_locks = {link: np.eye(4)}, [(link, False)], 0.0
        while stack:
            current, locked = stack.pop()
            for j in self.tree.children.get(current, []):
                if j.name in self.moving:
                    continue
                frames[j.child] = frames[current] @ self.transform(j)
                behind = locked or j.type != "fixed"
                if behind:
                    behind_locks += self.tree.links[j.child].mass
                stack.append((j.child, behind))
        return frames, behind_locks

    def body(self, frames: dict, owner: str) -> Body:
        """The merged body of the links in ``frames`` (link -> transform from the owner's frame)."""
        total = Body(0.0, np.zeros(3), np.zeros((3, 3)))
        for name, T in frames.items():
            link = self.tree.links[name]
            if link.mass == 0.0:
                continue
            total = total + self._own_body(link).moved(np.linalg.inv(T))
        if total.mass <= 0:
            fail(self.source, f"link {owner}.inertial.mass", "a moving link needs a positive mass (merged: "
                                                              f"{_names(frames)})")
        problem = inertia_problem(total.inertia)
        if problem:
            own = [f"{n} ({p})" for n in frames if self.tree.links[n].mass > 0
                   and (p := inertia_problem(self.tree.links[n].inertia))]
            culprits = f"; not physical on their own: {'; '.join(own)}" if own else ""
            fail(self.source, f"link {owner}.inertial.inertia", f"the moving body ({_names(frames)}) {problem}{culprits}")
        return total

    def robot(self, root: str, tip: str, name, title, filename) -> SpatialRobot:
        root_frames, fixed_mass = self.rigid(root)
        joints, bodies, friction, coulomb, merged, moving_mass = [], [], [], [], [], 0.0
        frames = root_frames
        for k, j in enumerate(self.chain):
            A = snap(frames[j.parent] @ self._origin(j))
            axis = self._axis(j)
            frames, behind = self.rigid(j.child)
            moving_mass += behind
            B = np.eye(4)
            body = self.body(frames, j.child)
            if k == len(self.chain) - 1 and tip != j.child:
                B = snap(frames[tip])             # L_n is the tip link's frame
                body = body.moved(B)
            joints.append(Joint(MOVABLE[j.type], A, axis, B))
            bodies.append(body)
            friction.append(self._dynamics(j, "damping"))
            coulomb.append(self._dynamics(j, "friction"))
            merged.append(sorted(frames))
        locks = Locks(dict(sorted(self.locked.items())), moving_mass, fixed_mass)
        details = {"tip": tip, "root": root, "joints": [j.name for j in self.chain], "links": merged,
                   "locked": locks.values, "locked_mass_merged": moving_mass, "locked_mass_on_base": fixed_mass}
        return SpatialRobot(name or identifier(self.tree.name), title or f"{self.tree.name} (URDF {filename}, tip {tip})",
                            tuple(joints), tuple(bodies), tuple(friction), np.array([0.0, 0.0, -9.81]), "urdf",
                            urdf=details, notice=locks.line(),
                            terms=JointTerms(len(joints), coulomb=tuple(coulomb) if any(coulomb) else None))

    # -- the numbers used, checked where they are used --------------------------------------------
    def _check(self, field: str, values) -> None:
        if problem := number_problem(values):
            fail(self.source, field, problem)

    def _origin(self, joint) -> np.ndarray:
        self._check(f"joint {joint.name}.origin", joint.origin)
        return joint.origin

    def _axis(self, joint) -> np.ndarray:
        axis = joint.axis
        self._check(f"joint {joint.name}.axis", axis)
        norm = np.linalg.norm(axis)
        if norm == 0:
            fail(self.source, f"joint {joint.name}.axis", "must not be zero")
        return axis / norm

    def _own_body(self, link) -> Body:
        field = f"link {link.name}.inertial"
        self._check(f"{field}.mass", [link.mass])
        if link.mass < 0:
            fail(self.source, f"{field}.mass", f"must be non-negative, got {link.mass:g}")
        self._check(f"{field}.origin", link.origin)
        self._check(f"{field}.inertia", link.inertia)
        R = link.origin[:3, :3]
        return Body(link.mass, link.origin[:3, 3].copy(), R @ link.inertia @ R.T)

    def _dynamics(self, joint, attribute: str) -> float:
        """<dynamics damping> (viscous) or <dynamics friction> (Coulomb): a number >= 0, 0 when absent."""
        field = f"joint {joint.name}.dynamics.{attribute}"
        text = getattr(joint, attribute)
        if text is None:
            return 0.0
        try:
            value = float(text)          # the reader keeps the attribute's text
        except (TypeError, ValueError):
            fail(self.source, field, f"must be a number, got {shown(text)}")
        self._check(field, [value])
        if value < 0:
            fail(self.source, field, f"must be non-negative, got {value:g}")
        return value


def _names(links, listed: int = LISTED) -> str:
    names = sorted(links)
    more = f" and {len(names) - listed} more" if len(names) > listed else ""
    return ", ".join(names[:listed]) + more
