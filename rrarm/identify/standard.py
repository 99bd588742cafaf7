"""The standard inertial parameters pi of each link, their physical meaning, and their map to the
base parameters (docs/identification.md "Physical consistency").

Spatial link (10): pi = (m, mx, my, mz, XX, XY, XZ, YY, YZ, ZZ): the mass, the first moment
h = m c and the inertia tensor about the link frame's origin, I_O = I_C + m (|c|^2 E - c c^T)
(the manifest's theta).  Its pseudo-inertia (Wensing, Kim & Slotine, "Linear matrix inequalities
for physically consistent inertial parameter identification", IEEE RA-L 2017)

    J = [[Sigma, h], [h^T, m]],   Sigma = 1/2 tr(I_O) E - I_O = integral of r r^T dm,

is positive semi-definite exactly when some mass distribution has these parameters (m >= 0, I_C
positive semi-definite with the triangle inequality).

Planar link (3): pi = (m, mx, Izz): the mass, the first moment along the link and the inertia about
the joint axis, Izz = I + m lc^2 (the standard theta of docs/robots.md; the paper's theta of rr
is another linear image of the same numbers).  A planar body's pseudo-inertia is the 3 x 3
[[S_xx, S_xy, h_x], [S_xy, S_yy, h_y], [h_x, h_y, m]] with Izz = S_xx + S_yy; with the centre of
mass on the link axis (h_y = 0) and S_xy, S_yy free, it can be made positive semi-definite exactly
when the 2 x 2

    J = [[Izz, mx], [mx, m]]  >= 0      (m >= 0, I = Izz - mx^2 / m >= 0)

(S_yy = S_xy = 0 gives it; conversely S_xx <= Izz and S_xx m >= h_x^2).  The planar analogue of the
3-D condition, then, is m >= 0 and a non-negative inertia about the centre of mass.

A robot that declares armature (docs/robots.md, "Joint terms") has n more entries after the links':
pi = (links..., Ia_1..Ia_n), the reflected armature Ia_i = Im_i gear_i^2 (physical when >= 0; the
gear ratio is known, as the geometry is).
"""
from __future__ import annotations

import numpy as np

from rrarm.model.base_parameters import base_matrix

SPATIAL = ("m", "mx", "my", "mz", "XX", "XY", "XZ", "YY", "YZ", "ZZ")
PLANAR = ("m", "mx", "Izz")
_TENSOR = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def is_spatial(robot) -> bool:
    return robot.manifest.get("kind") == "spatial"


def has_armature(robot) -> bool:
    return "armature" in robot.manifest.get("joint_terms", {}).get("declared", [])


def link_size(robot) -> int:
    return len(SPATIAL) if is_spatial(robot) else len(PLANAR)


def standard_names(robot) -> list[str]:
    return [f"{k}{i + 1}" for i in range(robot.n) for k in (SPATIAL if is_spatial(robot) else PLANAR)]


def tensor(six) -> np.ndarray:
    """The symmetric 3x3 of (xx, xy, xz, yy, yz, zz)."""
    T = np.empty((3, 3))
    for v, (i, j) in zip(six, _TENSOR):
        T[i, j] = T[j, i] = v
    return T


def pseudo_inertia(pi_link: np.ndarray) -> np.ndarray:
    """J of one link's standard parameters (4 x 4 spatial, 2 x 2 planar)."""
    pi_link = np.asarray(pi_link, float)
    if pi_link.size == len(PLANAR):
        m, mx, Izz = pi_link
        return np.array([[Izz, mx], [mx, m]])
    m, h, I_O = pi_link[0], pi_link[1:4], tensor(pi_link[4:])
    Sigma = 0.5 * np.trace(I_O) * np.eye(3) - I_O
    return np.block([[Sigma, h[:, None]], [h[None, :], np.array([[m]])]])


def smallest_eigenvalues(robot, pi: np.ndarray) -> np.ndarray:
    """Per link the smallest eigenvalue of its pseudo-inertia (>= 0: physically consistent)."""
    k = link_size(robot)
    return np.array([np.linalg.eigvalsh(pseudo_inertia(pi[i * k:(i + 1) * k]))[0] for i in range(robot.n)])


def of_parameters(robot, params: dict) -> np.ndarray:
    """pi of physical parameters by name (the robot's parameter names)."""
    out = []
    for i in range(1, robot.n + 1):
        m = params[f"m{i}"]
        if is_spatial(robot):
            c = np.array([params[f"c{a}{i}"] for a in "xyz"])
            I_C = tensor([params[f"I{k}{i}"] for k in ("xx", "xy", "xz", "yy", "yz", "zz")])
            I_O = I_C + m * (c @ c * np.eye(3) - np.outer(c, c))
            out += [m, *(m * c), *(I_O[i_, j_] for i_, j_ in _TENSOR)]
        else:
            lc, inertia = params[f"lc{i}"], params[f"I{i}"]
            out += [m, m * lc, inertia + m * lc ** 2]
    if has_armature(robot):
        out += [params[f"Im{i}"] * params[f"gear{i}"] ** 2 for i in range(1, robot.n + 1)]
    return np.array(out, float)


def to_parameters(robot, pi: np.ndarray, d: np.ndarray, names=None) -> dict[str, float]:
    """Physical parameters by name of standard parameters pi and the joint terms d (names: default
    the viscous d1..dn; the geometry L_i, g and the gear ratios are the robot's own)."""
    out = dict(robot.parameters)
    k = link_size(robot)
    for i in range(robot.n):
        link = pi[i * k:(i + 1) * k]
        m = float(link[0])
        if is_spatial(robot):
            c = link[1:4] / m
            I_C = tensor(link[4:]) - m * (c @ c * np.eye(3) - np.outer(c, c))
            out[f"m{i + 1}"] = m
            out.update({f"c{a}{i + 1}": float(v) for a, v in zip("xyz", c)})
            out.update({f"I{key}{i + 1}": float(I_C[a, b])
                        for key, (a, b) in zip(("xx", "xy", "xz", "yy", "yz", "zz"), _TENSOR)})
        else:
            lc = float(link[1]) / m
            out.update({f"m{i + 1}": m, f"lc{i + 1}": lc, f"I{i + 1}": float(link[2]) - m * lc ** 2})
    if has_armature(robot):
        for i in range(robot.n):
            out[f"Im{i + 1}"] = float(pi[robot.n * k + i]) / out[f"gear{i + 1}"] ** 2
    names = [f"d{i + 1}" for i in range(robot.n)] if names is None else names
    out.update({name: float(v) for name, v in zip(names, d)})
    return out


def base_map(robot) -> np.ndarray:
    """K : (n_b, len(pi)) with theta_b = K pi at the robot's geometry.  For a standard theta it is the
    manifest's base matrix; for the paper's theta (rr), whose entries are not linear in pi though
    theta_b is, K is read off the generated theta_b at parameters pi0 + delta e_k (exact: theta_b is
    linear in pi; checked at a second point)."""
    if robot.manifest.get("theta_kind") == "standard":
        return np.array(base_matrix(robot.folder, robot.p))
    pi0 = of_parameters(robot, robot.parameters)
    d = np.zeros(robot.n)

    def theta_b(pi):
        return robot.with_parameters(**to_parameters(robot, pi, d)).theta_b

    base0 = theta_b(pi0)
    steps = 0.05 * np.maximum(np.abs(pi0), 1e-3)
    K = np.column_stack([(theta_b(pi0 + steps[k] * np.eye(pi0.size)[k]) - base0) / steps[k]
                         for k in range(pi0.size)])
    probe = pi0 + 0.5 * steps
    if not np.allclose(K @ probe, theta_b(probe), rtol=1e-9, atol=1e-12):
        raise ValueError(f"robot {robot.name}: theta_b is not linear in the standard parameters")
    return K
