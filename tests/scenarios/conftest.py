"""Shared pieces of the scenario, controller and CLI tests.

The closed loops are compiled once and cached under $XDG_CACHE_HOME/rrarm (a first compile takes
about a second), so most runs here cost a fraction of a second.  Long runs that several tests
look at are module- or session-scoped fixtures.
"""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_DIR = ROOT / "scenarios"


def lyapunov(result, arm, theta, lam: float, Gamma: float, theta_slice: slice) -> np.ndarray:
    """V(t) = 1/2 (s^T H s + theta_tilde^T Gamma^-1 theta_tilde) at every sample (docs/design.md §3),
    with s = edot + lam e (the corrected sign), H of the TRUE arm at the sampled q, theta_tilde =
    theta_hat - theta, and e, edot against result.desired (the reference model's output under
    ModelReference).  lam and Gamma are the intended scalar gains (lam I, Gamma I): a broken
    controller is measured with the V of the correct law."""
    s = result.edot + lam * result.e
    H = arm.H_batch(np.ascontiguousarray(result.q))
    theta_tilde = result.xc[:, theta_slice] - theta
    return 0.5 * (np.einsum("ni,nij,nj->n", s, H, s) + np.sum(theta_tilde**2, axis=1) / Gamma)


@pytest.fixture(scope="session")
def paths():
    return SimpleNamespace(root=ROOT, scenarios=SCENARIO_DIR)


@pytest.fixture(scope="session")
def V():
    """The Lyapunov function of the adaptive law, as a function (see lyapunov above)."""
    return lyapunov


@pytest.fixture(scope="session")
def arm():
    import rrarm
    return rrarm.RRArm()
