"""Where every link of a planar chain is: the origin and the tip of each link for a joint
trajectory, in NumPy from the robot's manifest and description (docs/robots.md, "Geometry").

The generated code has the tip of the last link only (Robot.fk); a stick figure needs every
link, and the runtime never re-derives, so the chain is walked here:

    phi_i = phi_{i-1} + angle_i + (q_i if joint i is revolute)        (phi_0 = 0, from +x)
    origin_i = tip_{i-1} + (q_i if joint i is prismatic) e(phi_i)      (tip_0 = the base, 0)
    tip_i = origin_i + L_i e(phi_i),   e(phi) = (cos phi, sin phi)

The tests check tip_n against Robot.fk on every shipped robot (tests/numeric/test_animation.py).

A spatial robot (manifest kind 'spatial', docs/spatial.md) is walked by SpatialChain: its links by
the manifest's constant transforms, T_i = T_{i-1} A_i M_i(q_i) B_i.  ``stick`` gives the 3-D polyline
base -> joint 1 -> link frame 1 -> ... -> link frame n (the tip) that the animation draws in 3-D;
``points`` keeps the interface of Chain, projected on the base frame's x-z plane (a side view; z is
up for gravity (0, 0, -g)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Chain:
    """The geometry of a planar chain: joint types, link lengths L_i [m], fixed angles [rad]."""

    joint_types: tuple[str, ...]
    lengths: tuple[float, ...]
    angles: tuple[float, ...]

    @property
    def n(self) -> int:
        return len(self.joint_types)

    @classmethod
    def of(cls, robot, p=None) -> "Chain":
        """The chain of a rrarm.Robot; ``p`` (the plant's parameter vector, in the order of
        robot.parameter_names) overrides the lengths when given -- a run's true plant may differ
        from the robot's defaults."""
        if getattr(robot, "manifest", {}).get("kind") == "spatial":
            return SpatialChain.of(robot)
        values = robot.parameters if p is None else dict(zip(robot.parameter_names, map(float, p)))
        return cls(joint_types=tuple(robot.joint_types),
                   lengths=tuple(values[f"L{i + 1}"] for i in range(robot.n)),
                   angles=fixed_angles(robot))

    def points(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(origins, tips), each (N, n, 2), of q : (N, n) or (n,) (then (n, 2) each)."""
        q = np.asarray(q, float)
        single = q.ndim == 1
        Q = np.atleast_2d(q)
        if Q.shape[1] != self.n:
            raise ValueError(f"q must have {self.n} columns (one per joint), got shape {q.shape}")
        N = Q.shape[0]
        origins, tips = np.empty((N, self.n, 2)), np.empty((N, self.n, 2))
        phi, tip = np.zeros(N), np.zeros((N, 2))
        for i, kind in enumerate(self.joint_types):
            revolute = kind == "revolute"
            phi = phi + self.angles[i] + (Q[:, i] if revolute else 0.0)
            e = np.column_stack([np.cos(phi), np.sin(phi)])
            origin = tip + (0.0 if revolute else Q[:, i, None]) * e
            tip = origin + self.lengths[i] * e
            origins[:, i], tips[:, i] = origin, tip
        return (origins[0], tips[0]) if single else (origins, tips)

    def reach(self, q=None) -> float:
        """An upper bound of |tip| over the trajectory q (sum of the lengths, plus the largest
        prismatic extension in q when given): the half-width of a frame that holds every pose."""
        r = float(sum(self.lengths))
        if q is not None:
            Q = np.atleast_2d(np.asarray(q, float))
            r += sum(float(np.abs(Q[:, i]).max()) for i, k in enumerate(self.joint_types) if k == "prismatic")
        return r


def fixed_angles(robot) -> tuple[float, ...]:
    """The fixed joint angles angle_i of the robot's description (0 where a link states none).
    The manifest does not record them; the description copied into the generated folder does."""
    from rrfiles.yaml12 import load_yaml        # as rrarm-derive read it (YAML 1.2 numbers)
    path = robot.folder / "description.yaml"
    links = (load_yaml(path.read_text()) or {}).get("links", []) if path.is_file() else []
    angles = tuple(float(link.get("angle", 0.0)) for link in links)
    if len(angles) != robot.n:
        # No description beside the manifest (a hand-made folder): the chain without fixed angles.
        return (0.0,) * robot.n
    return angles


def _motion(kind: str, u: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4): rotation by q about the unit axis u (Rodrigues) or translation by q along it."""
    N = q.shape[0]
    T = np.tile(np.eye(4), (N, 1, 1))
    if kind == "revolute":
        K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        T[:, :3, :3] += np.sin(q)[:, None, None] * K + (1 - np.cos(q))[:, None, None] * (K @ K)
    else:
        T[:, :3, 3] = q[:, None] * u
    return T


@dataclass(frozen=True)
class SpatialChain:
    """A spatial chain from its manifest ('spatial': per joint A, axis, B): every link frame's
    origin, projected on the x-z plane.  The geometry is not a parameter of spatial robots, so a
    run's parameter vector does not change it."""

    joint_types: tuple[str, ...]
    A: tuple
    axes: tuple
    B: tuple

    @property
    def n(self) -> int:
        return len(self.joint_types)

    @classmethod
    def of(cls, robot) -> "SpatialChain":
        joints = robot.manifest["spatial"]["joints"]
        return cls(tuple(j["type"] for j in joints), tuple(np.array(j["A"]) for j in joints),
                   tuple(np.array(j["axis"]) for j in joints), tuple(np.array(j["B"]) for j in joints))

    def frames(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(joint frame origins, link frame origins), each (N, n, 3), in the base frame."""
        Q = np.atleast_2d(np.asarray(q, float))
        if Q.shape[1] != self.n:
            raise ValueError(f"q must have {self.n} columns (one per joint), got shape {np.shape(q)}")
        N = Q.shape[0]
        T = np.tile(np.eye(4), (N, 1, 1))
        joints, links = np.empty((N, self.n, 3)), np.empty((N, self.n, 3))
        for i, kind in enumerate(self.joint_types):
            T = T @ self.A[i]
            joints[:, i] = T[:, :3, 3]
            T = T @ _motion(kind, self.axes[i], Q[:, i]) @ self.B[i]
            links[:, i] = T[:, :3, 3]
        return joints, links

    def stick(self, q) -> np.ndarray:
        """(N, 2n + 1, 3) ((2n + 1, 3) for q : (n,)): the base origin, then per joint its joint frame's
        origin (T_{i-1} A_i) and its link frame's origin (T_i); the last point is the tip."""
        joints, links = self.frames(q)
        N = joints.shape[0]
        out = np.zeros((N, 2 * self.n + 1, 3))
        out[:, 1::2], out[:, 2::2] = joints, links
        return out[0] if np.ndim(q) == 1 else out

    def points(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(origins, tips) projected on (x, z), each (N, n, 2) ((n, 2) for q : (n,))."""
        joints, links = self.frames(q)
        origins, tips = joints[..., [0, 2]], links[..., [0, 2]]
        return (origins[0], tips[0]) if np.ndim(q) == 1 else (origins, tips)

    def reach(self, q=None) -> float:
        """Half-width of a frame holding every pose: the sum of the constant offsets' lengths (plus
        the largest prismatic extension in q)."""
        r = float(sum(np.linalg.norm(a[:3, 3]) + np.linalg.norm(b[:3, 3]) for a, b in zip(self.A, self.B)))
        if q is not None:
            Q = np.atleast_2d(np.asarray(q, float))
            r += sum(float(np.abs(Q[:, i]).max()) for i, k in enumerate(self.joint_types) if k == "prismatic")
        return r
