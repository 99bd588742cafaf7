"""Rotation vectors and matrices in NumPy (Rodrigues): the desired orientation of a pose task is
given as a rotation vector (rrarm.control.pose), and the workspace check's inverse kinematics
steps along the rotation still to do (rrarm.model.workspace)."""
from __future__ import annotations

import numpy as np


def rotation_matrix(r) -> np.ndarray:
    """R = exp(S(r)) of a rotation vector r [rad] (Rodrigues)."""
    r = np.asarray(r, float)
    angle = float(np.linalg.norm(r))
    if angle == 0.0:
        return np.eye(3)
    k = r / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def rotation_vector(R) -> np.ndarray:
    """The rotation vector of R (angle < pi), the inverse of rotation_matrix."""
    R = np.asarray(R, float)
    angle = float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-12:
        return w / 2
    return angle / (2 * np.sin(angle)) * w
