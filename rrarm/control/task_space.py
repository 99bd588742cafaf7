"""What the operational-space laws (opspace, force on a wall) share on any robot: its square task
coordinates, the singularity measure, the damped inverse of the task Jacobian and the inverse
kinematics of the logged joint-space reference.

Task coordinates come from the robot's manifest (derive/task.py): the tip position (x, y) for 2
joints, the tip position and the last link's angle (x, y, phi) for 3; the generated task_x, task_J,
task_Jdot give x(q), J(q) (square) and Jdot(q, qd).  A robot without them (the manifest's
task.refused says why) is refused by `task_of`.

Spatial robots (derive/spatial/task.py): the tip position (x, y, z) for 3 joints, task_J the linear
rows of the geometric Jacobian; the tip pose for 6 joints, task_J the whole 6 x 6 geometric Jacobian
and the orientation error from rotation matrices (rrarm.control.pose).

Singularity measure (docs/design.md §6): w = |det J| / scale.  The manifest's det_scale is a list of
parameter names whose product is the scale (planar robots: the first revolute links' lengths; rr and
planar3: L1 L2, so w = |sin q2|), or a number (spatial robots, whose lengths are fixed by the file and
not parameters: the largest |det J| over seeded configurations, a characteristic length^k).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca

from rrarm.model.workspace import det_scale_of


@dataclass(frozen=True)
class SingularityDamping:
    """Damped least squares inside the band w < w0 (w the singularity measure, module docstring)."""

    w0: float = 0.2        # rr, planar3: |sin q2| < 0.2, q2 within 11.5 deg of 0 or pi
    mu_max: float = 0.03   # damping at the singularity (the smallest singular value of the paper's
                           # arm's J is ~0.03 m at |sin q2| = 0.1)
    parametric: ClassVar[bool] = True      # w0 and mu_max may be symbols (rrarm.sim.twin)

    def __post_init__(self):
        if not (0 < self.w0 <= 1):
            raise ValueError(f"w0 must be in (0, 1], got {self.w0}")
        if not self.mu_max > 0:
            raise ValueError(f"mu_max must be positive, got {self.mu_max}")
        if not math.isfinite(self.mu_max * self.mu_max):      # the law uses mu_max^2
            raise ValueError(f"singularity.mu_max: {self.mu_max:g} is too large (mu_max^2 overflows a float64)")

    def mu2(self, w):
        """mu^2 = mu_max^2 (1 - (w / w0)^2) in the band, 0 outside (variable damping, Nakamura &
        Hanafusa 1986): continuous at w = w0."""
        return ca.if_else(w < self.w0, self.mu_max**2 * (1 - (w / self.w0) ** 2), 0)


def task_of(robot) -> dict:
    """The manifest's task entry of a robot with square task coordinates; ValueError otherwise."""
    task = robot.manifest.get("task") or {"refused": "its manifest has no task coordinates (derive it again)"}
    if "refused" in task:
        raise ValueError(f"robot {robot.name} has no square task coordinates: {task['refused']}")
    return task


def damped_inverse(J, mu2):
    """J# = J^T (J J^T + mu2 I)^-1; equal to J^-1 when mu2 = 0 and J is regular."""
    n = J.shape[0]
    A = ca.mtimes(J, J.T) + mu2 * ca.DM.eye(n)
    return ca.mtimes(J.T, ca.inv_minor(A))


class TaskFunctions:
    """x(q), J(q), Jdot(q, qd) of a robot's task coordinates and its singularity measure, on the
    robot's parameter vector p (the controller's belief: the lengths are known kinematics)."""

    def __init__(self, robot, functions):
        self.robot, self.info = robot, task_of(robot)
        self.m = len(self.info["coordinates"])
        self._fn = functions

    @property
    def has_orientation(self) -> bool:
        """Whether the task holds the last link's planar angle phi (planar3: the controller's phi_d)."""
        return "phi" in self.info["coordinates"]

    @property
    def has_pose(self) -> bool:
        """Whether the task is the tip pose of a 6-joint spatial robot (orientation error of
        rrarm.control.pose; the controller's orientation_d)."""
        return "orientation" in self.info

    @property
    def position_size(self) -> int:
        """Entries of the tip position in the task coordinates (2 planar, 3 spatial)."""
        return sum(1 for c in self.info["coordinates"] if c in ("x", "y", "z"))

    def x(self, q, p):
        return self._fn.task_x(q, p)

    def J(self, q, p):
        return self._fn.task_J(q, p)

    def Jdot(self, q, qd, p):
        return self._fn.task_Jdot(q, qd, p)

    def measure(self, det_J, p):
        """w = |det J| / scale (module docstring; the scale as rrarm.model.workspace.det_scale_of)."""
        names = self.robot.parameter_names
        return ca.fabs(det_J) / det_scale_of(self.info, {k: p[i] for i, k in enumerate(names)})

    def inverse_kinematics(self, x_d, p, elbow: int):
        """q_d of the task point x_d on the elbow branch (sign of sin q2), in closed form for the
        robots whose task workspace is the two-link annulus (manifest task.workspace: the tip for 2
        joints, the wrist x_w = x - L3 (cos phi, sin phi) for 3); None for the others."""
        ws = self.info.get("workspace")
        if not ws:
            return None
        names = self.robot.parameter_names
        L1, L2 = (p[names.index(k)] for k in ws["links"])
        xw = x_d[0:2]
        if ws["wrist_offset"] is not None:
            L3 = p[names.index(ws["wrist_offset"])]
            xw = xw - L3 * ca.vertcat(ca.cos(x_d[2]), ca.sin(x_d[2]))
        c2 = (ca.sumsqr(xw) - L1**2 - L2**2) / (2 * L1 * L2)
        c2 = ca.fmin(ca.fmax(c2, -1), 1)
        s2 = elbow * ca.sqrt(1 - c2**2)
        q2 = ca.atan2(s2, c2)
        q1 = ca.atan2(xw[1], xw[0]) - ca.atan2(L2 * s2, L1 + L2 * c2)
        if ws["wrist_offset"] is None:
            return ca.vertcat(q1, q2)
        return ca.vertcat(q1, q2, x_d[2] - q1 - q2)
