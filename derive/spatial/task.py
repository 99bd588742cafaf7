"""Task coordinates of a spatial chain for operational-space control (docs/spatial.md, docs/design.md §6):
as many coordinates as joints, so that the task Jacobian is square.

    n = 3:  x = p_tip (3,)                      task_J = J[0:3, :]  (the linear rows of the geometric J)
    n = 6:  the tip pose (p_tip, R_tip)         task_J = J           ([linear; angular], 6 x 6)

For the pose the orientation has no coordinates of its own: task_x is still p_tip, R_tip comes from
the `pose` function, and the law's orientation error is the vector part of the error quaternion of
R R_d^T (rrarm.control.pose; the manifest says so in `orientation`).

Other n have no square task here: `task_entry` returns the reason (`refused`), and the runtime refuses
operational-space scenarios on such robots with it.

Singularity measure.  The laws damp J^-1 where w = |det J| / scale < w0 (rrarm.control.task_space).  A
spatial robot's geometry (a, d, URDF origins) is fixed by its file, not a parameter of p, so the scale is
a number, not a product of parameter names as for the planar robots: the largest |det J| over
SCALE_SAMPLES seeded configurations (revolute q in [-pi, pi), prismatic q in [-1, 1] m), rounded to 6
significant digits.  It is a characteristic length^k (k the revolute joints: a revolute column of the
position rows is metres, a prismatic one dimensionless), and w is about 1 at the best-conditioned
configurations.  For elbow3 det J = a2 a3 sin q3 (a2 cos q2 + a3 cos(q2 + q3)) (the elbow stretched or
folded, or the tip on the waist's axis), so w vanishes on both singular families.  No closed-form
det J is written into the manifest (`det_J: null`); the workspace is checked by inverse kinematics
along the path (`workspace: null`, rrarm.model.workspace).
"""
from __future__ import annotations

import numpy as np

COORDINATES = {3: ("x", "y", "z"), 6: ("x", "y", "z", "wx", "wy", "wz")}
ORIENTATION = ("the tip frame's rotation R (pose); error e_o = vector part of the quaternion of R R_d^T with "
               "eta >= 0, rates omega = J[3:6] qd (rrarm.control.pose)")
SCALE_SAMPLES = 4096
SINGULAR = 1e-9          # a chain whose largest sampled |det J| is below this has no usable task


def task_rows(robot) -> list | None:
    """The rows of the geometric Jacobian [linear; angular] that form the square task Jacobian."""
    return {3: [0, 1, 2], 6: [0, 1, 2, 3, 4, 5]}.get(robot.n)


def refusal(robot) -> str | None:
    if robot.n not in COORDINATES:
        return (f"the task coordinates of a spatial robot are the tip position (3 joints) or the tip pose (6); "
                f"this robot has {robot.n} joint{'' if robot.n == 1 else 's'}")
    return None


def det_scale(robot, task_J) -> float:
    """The largest |det J| over SCALE_SAMPLES seeded configurations (module docstring)."""
    rng = np.random.default_rng(0)
    p = np.array(list(robot.defaults().values()))
    lo = np.array([-np.pi if k == "revolute" else -1.0 for k in robot.joint_types])
    Q = rng.uniform(lo, -lo, (SCALE_SAMPLES, robot.n))
    dets = np.array(task_J.map(SCALE_SAMPLES)(Q.T, np.tile(p[:, None], SCALE_SAMPLES))).reshape(robot.n, robot.n, -1,
                                                                                             order="F")
    largest = float(np.abs(np.linalg.det(np.moveaxis(dets, -1, 0))).max())
    return float(f"{largest:.6g}")


def task_entry(robot, functions: dict) -> dict:
    """The manifest's `task`: coordinates, det_J (null: no closed form), det_scale (a number), workspace
    (null: the path is checked by inverse kinematics); or `refused` with the reason."""
    why = refusal(robot)
    if why is not None:
        return {"refused": why}
    scale = det_scale(robot, functions["task_J"])
    if scale < SINGULAR:
        return {"refused": f"the task Jacobian is singular at every sampled configuration (|det J| <= {scale:.3g})"}
    return {"coordinates": list(COORDINATES[robot.n]), "det_J": None, "det_scale": scale,
            "det_scale_method": (f"the largest |det J| over {SCALE_SAMPLES} seeded configurations "
                                 "(derive/spatial/task.py)"),
            "workspace": None, **({"orientation": ORIENTATION} if robot.n == 6 else {})}
