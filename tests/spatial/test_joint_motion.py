"""derive/spatial/kinematics.py::_motion: a revolute joint's M(q) about a coordinate axis (written
with cos q and +-sin q directly) and about a general axis (Rodrigues) against SciPy's rotation by
the vector q u."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from derive.spatial.kinematics import _motion, _rodrigues

AXES = [*np.eye(3), *(-np.eye(3)), np.array([0.6, 0.0, 0.8]), np.array([0.0, -0.8, 0.6])]


@pytest.mark.parametrize("u", AXES, ids=lambda u: str(u.tolist()))
def test_rotation_about_the_axis(u):
    q = ca.SX.sym("q")
    M = ca.Function("M", [q], [_motion("revolute", u, q)])
    for angle in np.linspace(-3.0, 3.0, 13):
        expected = np.eye(4)
        expected[:3, :3] = Rotation.from_rotvec(angle * u).as_matrix()
        np.testing.assert_allclose(np.array(M(angle)), expected, atol=1e-15)


def test_a_coordinate_axis_is_cheaper_than_rodrigues():
    """About e_k the entries are cos q and +-sin q themselves; Rodrigues' formula (the general case)
    writes the diagonal as 1 - (1 - cos q), two more operations per entry."""
    q = ca.SX.sym("q")
    for u in np.eye(3):
        general = ca.SX.eye(4)
        general[:3, :3] = _rodrigues(u, q)
        ops = [ca.Function("M", [q], [M]).n_instructions() for M in (_motion("revolute", u, q), general)]
        assert ops[0] < ops[1], ops
