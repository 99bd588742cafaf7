"""The kinematics of a spatial chain (derive/spatial/model.py) as CasADi SX: the link transforms
(R_i, p_i) = T(L_{i-1} -> L_i) = A_i M(q_i) B_i, the joints' motion subspaces S_i in the link
frames, the poses base -> L_i and the joint axes in the base frame.  Shared by the recursions of
derive/spatial/dynamics.py (Newton-Euler) and derive/spatial/articulated.py (CRBA, ABA).

S_i = (s_w, s_v), the joint's motion in L_i (constant): revolute s_w = R_B^T u, s_v = R_B^T (u x p_B);
prismatic s_w = 0, s_v = R_B^T u.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .model import SpatialRobot


def dm(M) -> ca.SX:
    """A numeric array as a constant SX (its zeros fold away in products)."""
    return ca.SX(ca.DM(np.asarray(M, float)))


def cross(a, b):
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _rodrigues(u: np.ndarray, q) -> ca.SX:
    """Rotation by q about the unit axis u: R = E + sin q [u]x + (1 - cos q) [u]x^2."""
    K = dm([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    K2 = dm(np.outer(u, u) - np.eye(3))
    return ca.SX.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * K2


def _coordinate_axis(u: np.ndarray) -> int | None:
    """k when u = +-e_k (a coordinate axis), else None."""
    for k in range(3):
        if np.array_equal(np.abs(u), np.eye(3)[k]):
            return k
    return None


def _motion(kind: str, u: np.ndarray, q) -> ca.SX:
    """M(q) as a 4x4 SX: about/along u.  About a coordinate axis +-e_k (the DH case e_z, and a URDF's
    x or y joints) the rotation is written with cos q and +-sin q directly, as Rodrigues' formula
    gives it there: its entries 1 - (1 - cos q) would cost two operations each, and be other nodes
    than cos q for the products that follow."""
    T = ca.SX.eye(4)
    if kind == "revolute":
        k = _coordinate_axis(u)
        if k is not None:
            a, b = (k + 1) % 3, (k + 2) % 3                       # e_a x e_b = e_k
            s = ca.sin(q) * float(u[k])
            T[a, a], T[a, b], T[b, a], T[b, b] = ca.cos(q), -s, s, ca.cos(q)
        else:
            T[:3, :3] = _rodrigues(u, q)
    else:
        T[:3, 3] = dm(u) * q
    return T


@dataclass
class Kinematics:
    R: list        # R_i: L_i axes in L_{i-1}
    p: list        # p_i: origin of L_i in L_{i-1}
    S: list        # (s_w, s_v) per joint, numeric (3,), (3,) in L_i
    T0: list       # 4x4 base -> L_i
    axes: list     # joint axis in the base frame (3,) and a point on it, per joint


def kinematics(robot: SpatialRobot, q) -> Kinematics:
    R, p, S, T0, axes = [], [], [], [], []
    T = ca.SX.eye(4)
    for i, j in enumerate(robot.joints):
        Tj = ca.mtimes(T, dm(j.A))                    # the joint frame in the base frame
        axes.append((ca.mtimes(Tj[:3, :3], dm(j.axis)), Tj[:3, 3]))
        Ti = ca.mtimes([dm(j.A), _motion(j.kind, j.axis, q[i]), dm(j.B)])
        R.append(Ti[:3, :3])
        p.append(Ti[:3, 3])
        RB, pB = j.B[:3, :3], j.B[:3, 3]
        if j.kind == "revolute":
            S.append((RB.T @ j.axis, RB.T @ np.cross(j.axis, pB)))
        else:
            S.append((np.zeros(3), RB.T @ j.axis))
        T = ca.mtimes(T, Ti)
        T0.append(T)
    return Kinematics(R, p, S, T0, axes)


def motion_to_child(w, v, R, p):
    """X [w; v] = [R^T w; R^T (v + w x p)]: a motion of L_{i-1} in L_i."""
    Rt = R.T
    return ca.mtimes(Rt, w), ca.mtimes(Rt, v + cross(w, p))


def force_to_parent(n, f, R, p):
    """X^T [n; f] = [R n + p x R f; R f]: a force of L_i in L_{i-1}."""
    Rf = ca.mtimes(R, f)
    return ca.mtimes(R, n) + cross(p, Rf), Rf
