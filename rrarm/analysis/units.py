"""Units of the inertial parameters a figure shows: of each entry of theta (the manifest's 'theta'
expressions in the robot's parameters) and of each base combination (its 'theta_b' expression in
theta_k and the geometry), by dimensional analysis in kg, m and s.

The parameters' dimensions follow from their names (docs/robots.md): masses m_i [kg]; lengths L_i,
lc_i and centre-of-mass coordinates cx_i, cy_i, cz_i [m]; inertias I_i, Ixx_i .. Izz_i [kg m^2];
gravity g [m/s^2]; viscous friction d_i [N m s] at a revolute joint, [N s/m] at a prismatic one.
A sum takes its first term's dimension (theta's expressions are homogeneous)."""
from __future__ import annotations

import ast
import re

KG, M, S = (1, 0, 0), (0, 1, 0), (0, 0, 1)
NONE = (0, 0, 0)
_BY_NAME = ((re.compile(r"m\d+$"), KG), (re.compile(r"(L|lc|c[xyz])\d+$"), M),
            (re.compile(r"I([xyz]{2})?\d+$"), (1, 2, 0)), (re.compile(r"g$"), (0, 1, -2)))


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _scale(a, k):
    return tuple(x * k for x in a)


def parameter_dimension(name: str, joint_types=()) -> tuple:
    """(kg, m, s) exponents of a robot parameter (module docstring); ValueError for an unknown name."""
    match = re.fullmatch(r"d(\d+)", name)
    if match:
        i = int(match.group(1)) - 1
        prismatic = i < len(joint_types) and joint_types[i] == "prismatic"
        return (1, 0, -1) if prismatic else (1, 2, -1)
    for pattern, dimension in _BY_NAME:
        if pattern.match(name):
            return dimension
    raise ValueError(f"no unit known for the parameter {name!r}")


def dimension(expr: str, names: dict) -> tuple:
    """(kg, m, s) exponents of an expression of + - * / ** numbers and names (dimensions in `names`)."""
    def of(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return NONE
        if isinstance(node, ast.Name):
            if node.id not in names:
                raise ValueError(f"no unit known for {node.id!r} in {expr!r}")
            return names[node.id]
        if isinstance(node, ast.UnaryOp):
            return of(node.operand)
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, (ast.Add, ast.Sub)):
                return of(node.left)
            if isinstance(node.op, ast.Mult):
                return _add(of(node.left), of(node.right))
            if isinstance(node.op, ast.Div):
                return _add(of(node.left), _scale(of(node.right), -1))
            if isinstance(node.op, ast.Pow) and isinstance(node.right, ast.Constant):
                return _scale(of(node.left), node.right.value)
        raise ValueError(f"unsupported expression {ast.dump(node)} in {expr!r}")
    return of(ast.parse(expr, mode="eval").body)


def _power(symbol: str, k) -> str:
    return symbol if k == 1 else f"{symbol}^{k:g}"


def unit_text(dim: tuple) -> str:
    """kg m^2, N m, N m s, N s/m, m/s^2 ... of (kg, m, s) exponents; '-' for a pure number.  A force
    (kg m/s^2) is written with N: theta7 = m1 lc1 g of eq. 22 is a torque, N m."""
    if tuple(dim) == NONE:
        return "-"
    kg, m, s = dim
    if kg == 1 and s in (-2, -1):                 # N = kg m / s^2
        named, m, s = ["N"], m - 1, s + 2
    else:
        named = [_power("kg", kg)] if kg else []
    above = named + [_power(x, k) for x, k in (("m", m), ("s", s)) if k > 0]
    below = [_power(x, -k) for x, k in (("m", m), ("s", s)) if k < 0]
    return (" ".join(above) or "1") + ("/" + " ".join(below) if below else "")


def _theta_dimensions(robot, n: int) -> list[tuple]:
    info = robot.manifest
    exprs = info["theta_friction"] if n > len(info["theta"]) else info["theta"]
    names = {p: parameter_dimension(p, robot.joint_types) for p in info["parameters"]}
    return [dimension(e, names) for e in exprs[:n]]


def theta_units(robot, n: int) -> list[str]:
    """The unit of each of the n entries of theta (then d1..dn when n includes friction)."""
    return [unit_text(d) for d in _theta_dimensions(robot, n)]


def base_units(robot, n: int) -> list[str]:
    """The unit of each base combination of an n-entry theta (then d1..dn with friction)."""
    info = robot.manifest
    theta = _theta_dimensions(robot, n)
    dims = {p: parameter_dimension(p, robot.joint_types) for p in info["parameters"]}
    dims.update({f"theta{k + 1}": d for k, d in enumerate(theta)})
    return [unit_text(dimension(e, dims)) for e in info["theta_b"]] + [unit_text(d) for d in theta[len(info["theta"]):]]
