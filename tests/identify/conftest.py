"""Fixtures of the identification tests: the panda (example-robot-data's URDF, derived once per
session with rrarm-derive --tip panda_hand) and the PUMA 560, each with its MuJoCo model
(tests/identify/mujoco_models.py), and Fourier trajectories evaluated in closed form here."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from tests.identify.mujoco_models import PANDA_TIP, inverse_dynamics, panda_model, panda_urdf, puma_model

PUMA_DAMPING = np.array([0.5, 0.8, 0.3, 0.02, 0.02, 0.01])


@dataclass
class Arm:
    robot: object            # rrarm Robot whose parameters are MuJoCo's
    model: object            # mujoco.MjModel
    mid: np.ndarray          # the middle of the joints' ranges (trajectories swing about it)
    urdf: object = None

    def data(self, seed: int, period: float = 10.0, harmonics: int = 4, dt: float = 0.01, periods: int = 1,
             amplitude: float = 0.4):
        """(t, q, qd, qdd, tau): a random Fourier trajectory and MuJoCo's torques along it."""
        t, q, qd, qdd = fourier(self.robot.n, seed, period, harmonics, dt, periods, amplitude)
        q = q + self.mid
        return t, q, qd, qdd, inverse_dynamics(self.model, q, qd, qdd)


def fourier(n, seed, period, harmonics, dt, periods, amplitude):
    """q = sum_l a_l / (w l) sin(w l t) - b_l / (w l) cos(w l t) and its exact derivatives."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-amplitude, amplitude, (2, n, harmonics))
    t = np.arange(0.0, periods * period, dt)
    w, l = 2 * np.pi / period, np.arange(1, harmonics + 1)
    S, C = np.sin(np.outer(t, w * l)), np.cos(np.outer(t, w * l))
    q = S @ (a / (w * l)).T - C @ (b / (w * l)).T
    qd = C @ a.T + S @ b.T
    qdd = -S @ (a * w * l).T + C @ (b * w * l).T
    return t, q, qd, qdd


@pytest.fixture(scope="session")
def panda(tmp_path_factory):
    import rrarm
    from derive.cli import main as derive
    folder = tmp_path_factory.mktemp("panda")
    urdf = panda_urdf(folder / "panda.urdf")
    assert derive([str(urdf), "--tip", PANDA_TIP, "--out", str(folder / "generated")]) == 0
    robot = rrarm.Robot.load(str(folder / "generated"))
    lo = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    hi = -lo
    hi[3], hi[5] = -0.0698, 3.7525
    return Arm(robot, panda_model(urdf), 0.5 * (lo + hi), urdf)


@pytest.fixture(scope="session")
def puma():
    import rrarm
    robot = rrarm.Robot.load("puma560", **{f"d{i + 1}": float(v) for i, v in enumerate(PUMA_DAMPING)})
    return Arm(robot, puma_model(PUMA_DAMPING), np.zeros(6))


@pytest.fixture(scope="session", params=["panda", "puma"])
def arm(request):
    return request.getfixturevalue(request.param)
