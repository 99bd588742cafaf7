"""The base (identifiable) parameters theta_b = B theta, read from a robot's manifest
(generated/<robot>/manifest.json: 'theta_b').  For the paper's theta (rr, eq. 22) the entries are
sums of theta's, 'theta1 + theta2 + theta5'; for the standard theta they carry the known geometry,
'L1**2*theta4 + theta3' (docs/robots.md "Base parameters"), so B is evaluated numerically at the
robot's L_i and g (the plant's: a payload changes masses and inertias, never lengths or g)."""
from __future__ import annotations

import ast
import operator
from functools import lru_cache

import numpy as np

from rrarm.model.generated import DEFAULT_ROBOT, manifest, robot_folder

_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.Pow: operator.pow, ast.USub: operator.neg, ast.UAdd: operator.pos}


def _coefficients(expr: str, n_theta: int, known: dict) -> np.ndarray:
    """The row b with expr == b @ theta: expr is linear in theta1.. with coefficients in the known
    names (L_i, g).  Evaluated on the theta unit vectors, with a safe evaluator (numbers, the
    known names, theta_k, + - * / **): never eval()."""
    tree = ast.parse(expr, mode="eval").body

    def value(node, theta):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id.startswith("theta") and node.id[5:].isdigit():
                return theta[int(node.id[5:]) - 1]
            if node.id in known:
                return known[node.id]
            raise ValueError(f"unknown name {node.id!r} in base parameter {expr!r}")
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](value(node.left, theta), value(node.right, theta))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](value(node.operand, theta))
        raise ValueError(f"unsupported expression {ast.dump(node)} in base parameter {expr!r}")

    zero = np.zeros(n_theta)
    offset = value(tree, zero)
    if offset != 0:
        raise ValueError(f"base parameter {expr!r} is not linear in theta")
    return np.array([value(tree, np.eye(n_theta)[k]) for k in range(n_theta)])


def geometry(robot=DEFAULT_ROBOT, params=None) -> dict:
    """The names a theta_b expression may use besides theta_k (L_i, g), at `params` (a mapping or
    a vector in the order of the robot's parameter_names; default the robot's defaults)."""
    info = manifest(robot_folder(robot))
    names = info["parameters"]
    if params is None:
        values = dict(info["defaults"])
    elif isinstance(params, dict):
        values = {**info["defaults"], **params}
    else:
        values = dict(zip(names, map(float, np.asarray(params, float))))
    return {k: float(values[k]) for k in names if k.startswith("L") or k == "g"}


def base_matrix(robot=DEFAULT_ROBOT, params=None) -> np.ndarray:
    """(n_b, len(theta)) matrix with theta_b = base_matrix() @ theta, at the geometry of params
    (rr: (5, 9) of integers).  Read only (cached)."""
    g = geometry(robot, params)
    return _base_matrix(robot_folder(robot), tuple(sorted(g.items())))


@lru_cache(maxsize=64)
def _base_matrix(folder, known: tuple) -> np.ndarray:
    info = manifest(folder)
    n = len(info["theta"])
    M = np.array([_coefficients(expr, n, dict(known)) for expr in info["theta_b"]]).reshape(-1, n)
    M.flags.writeable = False      # cached: callers must not change it
    return M


def base_names(robot=DEFAULT_ROBOT) -> list[str]:
    """The base combinations as the manifest writes them ('theta1 + theta2 + theta5')."""
    return list(manifest(robot_folder(robot))["theta_b"])


def base_of(theta: np.ndarray, robot=DEFAULT_ROBOT, params=None) -> np.ndarray:
    """(..., len(theta)) theta -> (..., n_b) base parameters; with the friction entries d1..dn
    (and a robot's declared Coulomb and offset terms) appended (theta_friction), those follow the
    combinations (identifiable by themselves)."""
    B = base_matrix(robot, params)
    theta = np.asarray(theta, float)
    n = B.shape[1]
    if theta.shape[-1] == n:
        return theta @ B.T
    friction = len(manifest(robot_folder(robot))["theta_friction_names"])
    if theta.shape[-1] == friction:
        return np.concatenate([theta[..., :n] @ B.T, theta[..., n:]], axis=-1)
    raise ValueError(f"theta must have {n} or {friction} entries in its last axis, got shape {theta.shape}")
