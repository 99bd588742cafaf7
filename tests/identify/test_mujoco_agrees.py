"""Before MuJoCo measures anything: its inverse dynamics equal rrarm's on both arms (the panda
through MuJoCo's URDF parser and rrarm-derive's, the PUMA 560 through MjSpec from the DH table and
rrarm's DH reader), joint damping included."""
from __future__ import annotations

import numpy as np

from tests.identify.mujoco_models import inverse_dynamics


def test_inverse_dynamics_agree(arm):
    rng = np.random.default_rng(3)
    Q, QD, QDD = rng.uniform(-1.5, 1.5, (3, 40, arm.robot.n))
    mj = inverse_dynamics(arm.model, Q, QD, QDD)
    ours = arm.robot.inverse_dynamics_batch(Q, QD, QDD)
    assert np.abs(mj - ours).max() <= 1e-12 * max(1.0, np.abs(mj).max())
    # the damping is part of both: without it they differ
    assert np.abs(mj - (ours - QD * np.diag(arm.robot.D))).max() > 1e-6
