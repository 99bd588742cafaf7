"""Excitation design (rrarm.identify.excitation, rrarm-identify --design): the trajectory keeps the
limits everywhere (checked on a grid 100x finer than the design's, by the series' closed form
written here), starts at rest, and its condition number -- recomputed from the robot's base
regressor -- is the one reported and below the random start's.  Limits come from the URDF."""
from __future__ import annotations

import numpy as np
import pytest

from rrarm.cli.identify import DESIGN_HEADER, main
from rrarm.identify.excitation import SAMPLES, design, limits_of


def series(ref, t):
    w = 2 * np.pi / ref.period
    a, b = np.array(ref.a), np.array(ref.b)
    l = np.arange(1, a.shape[1] + 1)
    S, C = np.sin(np.outer(t, w * l)), np.cos(np.outer(t, w * l))
    q = np.array(ref.q0) + S @ (a / (w * l)).T - C @ (b / (w * l)).T
    return q, C @ a.T + S @ b.T, -S @ (a * w * l).T + C @ (b * w * l).T


@pytest.fixture(scope="module")
def planar3_design():
    import rrarm
    robot = rrarm.Robot.load("planar3")
    limits = limits_of(robot, {"qd_max": [1.0, 1.2, 1.5], "q_max": 1.0})
    return robot, design(robot, limits, harmonics=4, period=8.0, seed=3)


def test_limits_hold_between_the_grid_points(planar3_design):
    robot, d = planar3_design
    t = np.linspace(0.0, d.reference.period, 20_000)
    q, qd, qdd = series(d.reference, t)
    lim = d.limits
    assert np.all(q >= lim.q_min - 1e-12) and np.all(q <= lim.q_max + 1e-12)
    assert np.all(np.abs(qd) <= lim.qd_max + 1e-12) and np.all(np.abs(qdd) <= lim.qdd_max + 1e-12)
    np.testing.assert_allclose(lim.q_max, 1.0)
    np.testing.assert_allclose(lim.qd_max, [1.0, 1.2, 1.5])
    # starts at rest; the motion uses a good part of the allowed range
    _, qd0, qdd0 = series(d.reference, np.zeros(1))
    assert np.abs(qd0).max() < 1e-12 and np.abs(qdd0).max() < 1e-12
    assert np.abs(qd).max(axis=0).min() > 0.3 * lim.qd_max.min()


def test_condition_number_is_the_regressors(planar3_design):
    robot, d = planar3_design
    t = np.arange(SAMPLES) * d.reference.period / SAMPLES
    q, qd, qdd = series(d.reference, t)
    Yb = robot.Y_b_batch(q, qd, qd, qdd)
    W = np.concatenate([Yb, qd[:, :, None] * np.eye(3)[None]], axis=2).reshape(-1, Yb.shape[2] + 3)
    sv = np.linalg.svd(W, compute_uv=False)
    assert d.condition == pytest.approx(sv[0] / sv[-1], rel=1e-9)
    assert d.condition < 0.8 * d.condition_start


def test_urdf_limits(panda):
    lim = limits_of(panda.robot)
    lo = panda.mid - (np.array([2.8973, 1.7628, 2.8973, 1.501, 2.8973, 1.885, 2.8973]))
    np.testing.assert_allclose(lim.q_min, lo, atol=1e-12)
    np.testing.assert_allclose(lim.qd_max, [2.175] * 4 + [2.61] * 3)
    assert set(lim.source) == {"urdf"}


def test_design_cli_writes_a_scenario_rrarm_sim_runs(tmp_path, capsys):
    import rrarm
    out = tmp_path / "excite.yaml"
    assert main(["--design", "rr_standard", "--harmonics", "3", "--period", "4", "--out", str(out)]) == 0
    assert out.read_text().startswith(DESIGN_HEADER)
    result = rrarm.simulate(rrarm.load_scenario(out).with_horizon(1.0))
    e = np.abs(result.q - result.desired["q_d"]).max()
    assert e < 1e-6                                  # starts on the trajectory, at rest
    # a second design replaces the first; a user's file is never replaced
    assert main(["--design", "rr_standard", "--harmonics", "3", "--seed", "2", "--out", str(out)]) == 0
    mine = tmp_path / "mine.yaml"
    mine.write_text("name: mine\n")
    capsys.readouterr()
    assert main(["--design", "rr_standard", "--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert "was not written by rrarm-identify --design" in err and mine.read_text() == "name: mine\n"


@pytest.mark.parametrize("args, message", [
    (["--qd-max", "1,2,3"], "--qd-max: one value or 2 (one per joint), got 3"),
    (["--q-min", "x"], "--q-min: a number or a comma-separated list"),
    (["--q-min", "1", "--q-max", "0.5"], "the limits need q_min < q_max"),
    (["--harmonics", "1"], "--harmonics: at least 2"),
    (["--plant-param", "m9=1"], "--plant-param: 'm9=1': NAME=VALUE"),
    (["--plant-param", "m1=-1"], "--plant-param: m1 must be positive"),
])
def test_design_bad_options(tmp_path, capsys, args, message):
    out = tmp_path / "x.yaml"
    assert main(["--design", "rr_standard", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and not out.exists()
