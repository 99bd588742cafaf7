"""The spatial serial chain every description (DH table, URDF) is reduced to, and the inertia
helpers shared by the readers.

Link i has a frame L_i fixed to it; with L_0 the base frame,

    T(L_{i-1} -> L_i) = A_i  M_i(q_i)  B_i

A_i, B_i constant 4x4 transforms, M_i a rotation by q_i about the unit axis u_i (revolute) or a
translation by q_i along it (prismatic), u_i in the frame after A_i.  Standard DH: A = I,
M = Rz(q) or Tz(q), B = Rz(theta) Tz(d) Tx(a) Rx(alpha).  Modified DH: A = Rx(alpha) Tx(a),
B = Rz(theta) Tz(d).  URDF: A = the joint's origin (fixed joints folded in), B = I.  The tip is the
origin of L_n (a URDF tip link behind fixed joints becomes L_n: the last link is re-expressed there).

Per link: mass m, centre of mass c (in L_i), inertia tensor I_C about the centre of mass (axes of
L_i), viscous joint friction d.  Entries that come out of cos/sin within 1e-15 of 0, +-1/2, +-1,
+-sqrt(2)/2, +-sqrt(3)/2 are snapped to those values, so alpha = pi/2 gives exact zeros (sparser,
shorter code) -- the "exact trig of the DH alphas".
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..joints import JointTerms

_EXACT = (0.0, 0.5, 1.0, math.sqrt(0.5), math.sqrt(0.75))


def snap(T: np.ndarray) -> np.ndarray:
    out = np.array(T, float)
    for idx, v in np.ndenumerate(out):
        for e in _EXACT:
            if abs(abs(v) - e) < 1e-15:
                out[idx] = math.copysign(e, v) if e else 0.0
    return out


def rot(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    T = np.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return snap(T)


def trans(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def axis_motion(kind: str, u: np.ndarray, q: float) -> np.ndarray:
    """M(q) of a joint as a number (a locked joint's): rotation by q about the unit axis u
    (Rodrigues: E + sin q [u]x + (1 - cos q) [u]x^2) or translation by q along it."""
    T = np.eye(4)
    if kind == "revolute":
        K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        T[:3, :3] += math.sin(q) * K + (1 - math.cos(q)) * (K @ K)
    else:
        T[:3, 3] = np.asarray(u) * q
    return T


# Principal moments may fall this far (relative to the trace) below 0 and below the triangle
# inequality: the rounding of a tensor rotated into a link frame or summed by the parallel-axis
# theorem (1e-16 relative), and of files that print 6-9 digits.
INERTIA_TOL = 1e-9


def inertia_problem(I: np.ndarray) -> str | None:
    """Why a 3x3 inertia tensor about a centre of mass is not physical (None when it is):
    symmetric, positive semi-definite, principal moments obeying the triangle inequality
    I1 + I2 >= I3 -- each within INERTIA_TOL x trace.  A zero principal moment is physical (a thin
    rod about its axis, a point mass: all three zero)."""
    I = np.asarray(I, float)
    if I.shape != (3, 3) or not np.all(np.isfinite(I)):
        return "must be a finite 3x3 matrix"
    if not np.allclose(I, I.T, rtol=0, atol=1e-12 * max(1.0, np.abs(I).max())):
        return "is not symmetric"
    eig = np.linalg.eigvalsh(I)
    tol = INERTIA_TOL * max(abs(eig).sum(), np.finfo(float).tiny)
    if eig[0] < -tol:
        return f"is not positive semi-definite (principal moments {', '.join(f'{e:.6g}' for e in eig)})"
    if eig[0] + eig[1] < eig[2] - tol:
        return (f"violates the triangle inequality of principal moments ({eig[0]:.6g} + {eig[1]:.6g} < "
                f"{eig[2]:.6g})")
    return None


@dataclass(frozen=True)
class Body:
    """A rigid body's inertial parameters in some frame F: m, c (in F), I_C (about c, axes of F)."""
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def moved(self, T: np.ndarray) -> "Body":
        """The same body seen from frame F' where T = T(F -> F') (F' in F)."""
        R, t = T[:3, :3], T[:3, 3]
        return Body(self.mass, R.T @ (self.com - t), R.T @ self.inertia @ R)

    def __add__(self, other: "Body") -> "Body":
        """Two bodies rigidly joined (both in the same frame): parallel-axis theorem
        I = sum_k I_k + m_k (|r_k|^2 E - r_k r_k^T), r_k = c_k - c."""
        m = self.mass + other.mass
        if m == 0:
            return Body(0.0, np.zeros(3), np.zeros((3, 3)))
        c = (self.mass * self.com + other.mass * other.com) / m
        inertia = np.zeros((3, 3))
        for b in (self, other):
            r = b.com - c
            inertia += b.inertia + b.mass * (r @ r * np.eye(3) - np.outer(r, r))
        return Body(m, c, inertia)


@dataclass(frozen=True)
class Joint:
    kind: str                 # revolute | prismatic
    A: np.ndarray             # 4x4, L_{i-1} -> joint frame
    axis: np.ndarray          # (3,) unit vector in the joint frame
    B: np.ndarray             # 4x4, moved joint frame -> L_i


@dataclass(frozen=True)
class SpatialRobot:
    """What derive/spatial/dynamics.py derives: the chain, its bodies (defaults of the parameters),
    friction, gravity (3,) in the base frame."""
    name: str
    title: str
    joints: tuple
    bodies: tuple             # Body per link, in L_i
    friction: tuple           # d_i viscous
    gravity: np.ndarray
    source: str               # 'dh standard', 'dh modified', 'urdf'
    theta: str = "standard"
    urdf: dict | None = None  # a URDF's chain: tip, root, joint names, merged links, locked joints (manifest)
    notice: str = ""          # one line rrarm-derive prints (the locked joints and the mass merged)
    extra_files: tuple = ()   # (file name, bytes) written into the generated folder beside the description
    terms: JointTerms | None = None   # armature, Coulomb friction, offsets (derive/joints.py); None: none

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_terms(self) -> JointTerms:
        return self.terms if self.terms is not None else JointTerms(self.n)

    @property
    def joint_types(self) -> tuple:
        return tuple(j.kind for j in self.joints)

    def defaults(self) -> dict[str, float]:
        """Default physical parameters by name, in the order of the generated functions' input p."""
        out: dict[str, float] = {}
        for i, b in enumerate(self.bodies, start=1):
            out[f"m{i}"] = float(b.mass)
            out.update({f"c{a}{i}": float(v) for a, v in zip("xyz", b.com)})
            out.update({f"I{k}{i}": float(b.inertia[INERTIA_INDEX[k]]) for k in INERTIA_KEYS})
        out.update({f"d{i}": float(d) for i, d in enumerate(self.friction, start=1)})
        out.update(self.joint_terms.defaults())
        return out


# The 6 independent entries of a symmetric inertia tensor, in SymPyBotics' order (xx xy xz yy yz zz).
INERTIA_KEYS = ("xx", "xy", "xz", "yy", "yz", "zz")
INERTIA_INDEX = {"xx": (0, 0), "xy": (0, 1), "xz": (0, 2), "yy": (1, 1), "yz": (1, 2), "zz": (2, 2)}


def parameter_names(n: int, terms: JointTerms | None = None) -> list[str]:
    names = []
    for i in range(1, n + 1):
        names += [f"m{i}", f"cx{i}", f"cy{i}", f"cz{i}", *(f"I{k}{i}" for k in INERTIA_KEYS)]
    return names + [f"d{i}" for i in range(1, n + 1)] + (terms.parameter_names() if terms is not None else [])


def theta_names(n: int, terms: JointTerms | None = None) -> list[str]:
    """Standard inertial parameters per link: m, m c (3), inertia about the link frame's origin (6);
    then the reflected armature Ia_i when declared."""
    names = []
    for i in range(1, n + 1):
        names += [f"m{i}", f"mx{i}", f"my{i}", f"mz{i}", *(f"{k.upper()}{i}" for k in INERTIA_KEYS)]
    return names + (terms.theta_names() if terms is not None else [])
