"""The workspace of a robot's task coordinates and its singular configurations, for checking a
desired task path before a run (operational-space and force control).

Two-link annulus (the manifest's task.workspace: rr, rr_standard, and planar3 through its wrist
x_w = x - L3 (cos phi, sin phi), derive/task.py): checked exactly, as below.  Other robots (rp, the
spatial robots: the same code in 3-D): the path is followed by inverse kinematics from plant.q0 (Newton steps, continuation along the path) and
refused where it is out of reach or where the singularity measure w drops below the damping band w0
(rrarm.control.task_space).

The tip reaches |x| in [|L1 - L2|, L1 + L2]; det J = L1 L2 sin q2 vanishes exactly on the two
boundary circles: |x| = L1 + L2 (arm stretched, q2 = 0) and |x| = |L1 - L2| (arm folded,
q2 = pi).  So the distance of a point from the singular configurations, measured in the plane,
is its radial distance to the nearer boundary circle,

    d(x) = min(L1 + L2 - |x|, |x| - |L1 - L2|),

and near the outer circle |sin q2| ~ sqrt(2 (L1 + L2) d / (L1 L2)) (for the paper's arm and
d = 0.05 m: q2 ~ 0.55 rad, |sin q2| ~ 0.5).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from rrarm.model.rotations import rotation_vector


def sample_path(path, t_final: float, spacing: float, max_samples: int = 400_001) -> tuple[np.ndarray, np.ndarray]:
    """(t, x_d) of a CasADi path t -> x_d (2,) sampled every `spacing` s on [0, t_final]
    (fewer samples if that would exceed max_samples), both ends included."""
    n = min(max_samples, max(2, int(math.ceil(t_final / spacing)) + 1))
    t = np.linspace(0.0, t_final, n)
    ts = ca.SX.sym("t")
    f = ca.Function("path", [ts], [ca.densify(path(ts))])
    x = np.array(f.map(n)(t[None, :])).T
    return t, x


def check_path(t: np.ndarray, x: np.ndarray, L1: float, L2: float, min_distance: float,
               what: str = "end-effector") -> str | None:
    """None if every sample of the path x (N, 2) lies inside the workspace at least min_distance
    [m] from the singular circles; else one line naming the first offending time and point
    (a sample outside the workspace is reported before one that is only close)."""
    r = np.hypot(x[:, 0], x[:, 1])
    outer, inner = L1 + L2, abs(L1 - L2)
    outside = (r > outer) | (r < inner)

    def point(k):
        return f"t = {t[k]:.4g} s: x_d = ({x[k, 0]:.4g}, {x[k, 1]:.4g}) m, |x_d| = {r[k]:.4g} m"

    if outside.any():
        k = int(np.argmax(outside))
        side = (f"> L1 + L2 = {outer:.4g} m" if r[k] > outer else f"< |L1 - L2| = {inner:.4g} m")
        return f"the desired {what} path leaves the workspace at {point(k)} {side}"
    d_out, d_in = outer - r, r - inner
    near = np.minimum(d_out, d_in) < min_distance
    if near.any():
        k = int(np.argmax(near))
        if d_out[k] <= d_in[k]:
            where = f"the singular circle |x| = L1 + L2 = {outer:.4g} m (arm stretched, q2 = 0)"
        else:
            where = f"the singular circle |x| = |L1 - L2| = {inner:.4g} m (arm folded, q2 = pi)"
        return (f"the desired {what} path passes within {min_distance:g} m of a singular configuration "
                f"at {point(k)}, {min(d_out[k], d_in[k]):.3g} m from {where}")
    return None


def det_scale_of(task: dict, parameters: dict) -> float:
    """The scale of the singularity measure w = |det J| / scale: the manifest's det_scale, a number
    (spatial robots) or parameter names whose product it is (planar robots; docs/design.md §6)."""
    scale = task["det_scale"]
    if isinstance(scale, (int, float)):
        return float(scale)
    product = 1.0
    for k in scale:                   # a plain product: parameters may be CasADi symbols (the law's belief)
        product = product * parameters[k]
    return product


NUMERIC_SAMPLES = 4000      # path samples followed by inverse kinematics (robots without the annulus)
# Verdicts of the inverse-kinematics walk (0.1-0.3 s on a 6-joint arm) by everything they depend on:
# a scenario loaded again (a sweep's runs, a comparison's controllers, a notebook) is not walked again.
_VERDICTS: dict = {}
VERDICTS_KEPT = 64


def check_task_path_of(robot, task: dict, t, x, q0, min_distance: float, w0: float, R_d=None) -> str | None:
    """None if the desired task path x (N, m) is fine for the robot (module docstring), else one line.
    For the tip pose (6-joint spatial robots) x holds the position path first and R_d is the desired
    orientation held: inverse kinematics then solves for both."""
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (t, x, q0, np.asarray(robot.p, float))]
    key = (str(getattr(robot, "folder", robot.name)), getattr(robot, "manifest", {}).get("input_hash"), repr(task),
           float(min_distance), float(w0),
           None if R_d is None else np.asarray(R_d, float).tobytes(), *((a.shape, a.tobytes()) for a in arrays))
    if key not in _VERDICTS:
        if len(_VERDICTS) >= VERDICTS_KEPT:
            _VERDICTS.pop(next(iter(_VERDICTS)))          # the oldest
        _VERDICTS[key] = _check_task_path(robot, task, t, x, q0, min_distance, w0, R_d)
    return _VERDICTS[key]


def _check_task_path(robot, task: dict, t, x, q0, min_distance: float, w0: float, R_d=None) -> str | None:
    ws = task.get("workspace")
    par = robot.parameters
    if ws:
        L1, L2 = (par[k] for k in ws["links"])
        if ws["wrist_offset"] is None:
            return check_path(t, x, L1, L2, min_distance)
        L3 = par[ws["wrist_offset"]]
        wrist = x[:, :2] - L3 * np.column_stack([np.cos(x[:, 2]), np.sin(x[:, 2])])
        return check_path(t, wrist, L1, L2, min_distance, what=f"wrist (tip - {L3:g} m along phi_d)")
    scale = det_scale_of(task, par)
    keep = np.unique(np.linspace(0, len(t) - 1, min(len(t), NUMERIC_SAMPLES)).round().astype(int))
    q = np.asarray(q0, float)
    for k in keep:
        q, residual = _newton(robot, q, x[k]) if R_d is None else _newton_pose(robot, q, x[k, :3], R_d)
        shown = x[k] if R_d is None else x[k, :3]
        where = f"t = {t[k]:.4g} s: x_d = ({', '.join(f'{v:.4g}' for v in shown)})"
        if residual > 1e-6:
            return f"the desired task path is out of reach at {where} (inverse kinematics residual {residual:.3g})"
        w = abs(np.linalg.det(robot.task_J(q))) / scale
        if w < w0:
            return (f"the desired task path comes near a singular configuration at {where}: "
                    f"|det J| / scale = {w:.3g} < singularity.w0 = {w0:g}")
    return None


def _newton(robot, q, x_d, iterations: int = 30):
    """q near q with task_x(q) = x_d (least-squares Newton steps), and the residual |task_x(q) - x_d|."""
    for _ in range(iterations):
        r = x_d - robot.task_x(q)
        if np.linalg.norm(r) < 1e-12:
            break
        q = q + np.linalg.lstsq(robot.task_J(q), r, rcond=None)[0]
    return q, float(np.linalg.norm(x_d - robot.task_x(q)))


def _pose_residual(robot, q, p_d, R_d) -> np.ndarray:
    """[p_d - p(q); r], r the rotation vector of R_d R(q)^T (the rotation still to do, base frame)."""
    T = robot.pose(q)
    return np.concatenate([p_d - T[:3, 3], rotation_vector(R_d @ T[:3, :3].T)])


def _newton_pose(robot, q, p_d, R_d, iterations: int = 30):
    """q near q with the tip at p_d in the orientation R_d (Newton steps on the 6 x 6 geometric J)."""
    for _ in range(iterations):
        r = _pose_residual(robot, q, p_d, R_d)
        if np.linalg.norm(r) < 1e-12:
            break
        q = q + np.linalg.lstsq(robot.task_J(q), r, rcond=None)[0]
    return q, float(np.linalg.norm(_pose_residual(robot, q, p_d, R_d)))
