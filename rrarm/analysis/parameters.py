"""The adaptive parts of a run: theta_hat, the plant's true theta, and their base (identifiable)
combinations (docs/design.md §2, docs/robots.md "Base parameters")."""
from __future__ import annotations

import re

import numpy as np

THETA_HAT = re.compile(r"theta_hat(\d+)$")
FRICTION_NAMES = ("d1", "d2")


# -- base parameters ----------------------------------------------------------------------------
# Every function takes the run's robot (arm_of(result); default rr) and, for the base combinations
# of a standard theta that carry the geometry (L1**2*theta4 + theta3), the plant's parameters.
def base_names(robot=None) -> list[str]:
    """The base combinations as written in the robot's manifest, e.g. 'theta1 + theta2 + theta5' (rr)."""
    from rrarm.model.base_parameters import base_names as names
    return names(_folder(robot))


def base_matrix(robot=None, params=None) -> np.ndarray:
    """B : (n_b, len(theta)), theta_b = B theta, read from the manifest's theta_b strings by
    rrarm.model.base_parameters at the geometry of params (rr: (5, 9), docs/design.md §2:
    theta1+theta2+theta5, theta3+theta6, theta4, theta7+theta8, theta9).  Then Y theta = Y_b B theta.
    A copy: callers may modify it."""
    from rrarm.model.base_parameters import base_matrix as cached
    return np.array(cached(_folder(robot), params), float)


def base_of(theta, robot=None, params=None) -> np.ndarray:
    """Base parameters of theta : (..., len(theta)) -> (..., n_b) (rr: 9 -> 5).  With the friction
    entries, (..., len(theta) + n) -> (..., n_b + n): the combinations followed by d1..dn (which are
    identifiable by themselves)."""
    from rrarm.model.base_parameters import base_of as of
    return of(theta, _folder(robot), params)


def arm_of(result):
    """(robot, parameters at the first sample) of an arm run, (None, None) otherwise (linear,
    mass-spring, or a result.p that is not the robot's parameters).  The robot is
    rrarm.analysis.run_robot.robot_of's reading of result.meta (runs without one are of rr)."""
    from rrarm.analysis.run_robot import plant_parameters, robot_of
    robot = robot_of(result)
    P = None if robot is None else plant_parameters(result, robot)
    return (None, None) if P is None else (robot, P[0])


def _folder(robot):
    return "rr" if robot is None else robot.folder


# -- the adaptive parts of a result ------------------------------------------------------------------
def theta_hat_of(result) -> np.ndarray | None:
    """(N, 9) or (N, 11): the controller states named theta_hat1.. in index order; None if absent."""
    found = {}
    for j, name in enumerate(result.xc_names):
        m = THETA_HAT.match(name)
        if m and int(m.group(1)) not in found:
            found[int(m.group(1))] = j
    if not found:
        return None
    n = max(found)
    if sorted(found) != list(range(1, n + 1)):
        raise ValueError(f"theta_hat states are not contiguous: {sorted(found)}")
    return result.xc[:, [found[k] for k in range(1, n + 1)]]


def true_theta(result, n: int = 9) -> np.ndarray | None:
    """(N, n) theta of the plant's true parameters at each sample (rr: eq. 22, n = 9), or with
    d1..dn appended (n = len(theta) + joints); None when the plant is not an arm, or n is neither."""
    robot, _ = arm_of(result)
    if robot is None or n not in (len(robot.theta_names), len(robot.theta_friction_names)):
        return None
    # p is piecewise constant (it changes at payload events only): one theta per run of equal rows,
    # found by comparing neighbours (np.unique's sort of 40 000 rows took 0.14 s of a run).
    p = np.asarray(result.p)
    starts = np.flatnonzero(np.r_[True, np.any(p[1:] != p[:-1], axis=1)])
    per_run = []
    for k in starts:
        arm = robot.with_parameters(**dict(zip(robot.parameter_names, map(float, p[k]))))
        per_run.append(arm.theta_friction if n > len(robot.theta_names) else arm.theta)
    return np.repeat(np.asarray(per_run), np.diff(np.r_[starts, len(p)]), axis=0)


def _friction_names(n: int, robot) -> list[str]:
    if robot is None:
        return list(FRICTION_NAMES) if n == 11 else []
    if n <= len(robot.theta_names):
        return []
    if robot.manifest.get("theta_kind") == "paper":      # eq. 22's theta10.. are the d_i (no joint terms)
        return [f"d{i + 1}" for i in range(robot.n)]
    return list(robot.theta_friction_names[len(robot.theta_names):])   # d_i, then the declared Fc_i, offset_i


def theta_names(n: int = 9, robot=None) -> list[str]:
    """The robot's theta names (rr: theta1..theta9 of eq. 22; standard: m1 mx1 Izz1 ...), then d1..dn."""
    names = [f"theta{i + 1}" for i in range(9)] if robot is None else list(robot.theta_names)
    return names + _friction_names(n, robot)


def base_labels(n: int = 9, robot=None) -> list[str]:
    return base_names(robot) + _friction_names(n, robot)


def base_error_history(result) -> np.ndarray | None:
    """(N,) ||base_of(theta_hat(t)) - theta_b(t)|| / ||theta_b(t)||, or None (no theta_hat / not the arm)."""
    hat = theta_hat_of(result)
    true = None if hat is None else true_theta(result, hat.shape[1])
    if true is None:
        return None
    robot, params = arm_of(result)
    bh, bt = base_of(hat, robot, params), base_of(true, robot, params)
    return np.linalg.norm(bh - bt, axis=1) / np.linalg.norm(bt, axis=1)


def _estimate(hat: np.ndarray, true: np.ndarray | None, names: list[str]) -> dict:
    """Estimate vs truth: error = hat - true, abs_error = |error|, rel_error = |error| / |true|
    (None where true = 0), error_norm = ||error||_2, relative_error = ||error||_2 / ||true||_2."""
    out = {"names": names, "estimate": hat, "true": true}
    if true is None:
        return out
    err = hat - true
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(true != 0, np.abs(err) / np.abs(true), np.nan)
    norm_true = np.linalg.norm(true)
    out.update({"error": err, "abs_error": np.abs(err), "rel_error": rel, "error_norm": np.linalg.norm(err),
                "relative_error": np.linalg.norm(err) / norm_true if norm_true > 0 else np.nan})
    return out


def _parameters_at(hat: np.ndarray, true: np.ndarray | None, i: int, robot=None, params=None) -> dict:
    """{'theta': ..., 'base_parameters': ...} at sample i (see _estimate); robot, params: arm_of(result)."""
    n = hat.shape[1]
    if true is None and robot is not None and n not in (len(robot.theta_names), len(robot.theta_friction_names)):
        return {"theta": _estimate(hat[i], None, [f"theta{k + 1}" for k in range(n)])}
    return {"theta": _estimate(hat[i], None if true is None else true[i], theta_names(n, robot)),
            "base_parameters": _estimate(base_of(hat[i], robot, params),
                                         None if true is None else base_of(true[i], robot, params),
                                         base_labels(n, robot))}
