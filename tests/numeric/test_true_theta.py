"""true_theta: theta of the plant's parameters at every sample, for a p that changes at events and
may come back to an earlier value (each sample against the robot's own theta of its row)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import rrarm
from rrarm.analysis.parameters import true_theta


@pytest.mark.parametrize("robot, friction", [("rr", False), ("rr", True), ("planar3", False)])
def test_true_theta_per_sample(robot, friction):
    r = rrarm.Robot.load(robot)
    a, b = r.p, r.with_payload(2.0).p
    p = np.vstack([np.tile(a, (5, 1)), np.tile(b, (3, 1)), np.tile(a, (4, 1)), b[None, :]])   # A B A B
    result = SimpleNamespace(p=p, meta={"robot": robot}, q=np.zeros((len(p), r.n)))
    n = len(r.theta_friction_names if friction else r.theta_names)
    got = true_theta(result, n)
    for k, row in enumerate(p):
        arm = r.with_parameters(**dict(zip(r.parameter_names, row)))
        np.testing.assert_array_equal(got[k], arm.theta_friction if friction else arm.theta)
