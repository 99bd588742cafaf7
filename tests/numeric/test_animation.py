"""rrarm.analysis.kinematics (every link's origin and tip, in NumPy from the manifest) against the
generated forward kinematics, poses worked out by hand, and the GIF of rrarm.analysis.animation on
synthetic runs of 1, 2 and 3 joints."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

import rrarm
from rrarm.analysis.animation import MAX_FRAMES, frame_indices, frame_plan, robot_of, write_animation
from rrarm.analysis.kinematics import Chain

GIF_MAGIC = b"GIF89a"


@pytest.mark.parametrize("name", ["rr", "rr_standard", "planar3", "rp"])
def test_last_tip_is_the_generated_fk_at_random_q(name):
    robot = rrarm.Robot.load(name)
    chain = Chain.of(robot)
    rng = np.random.default_rng(7)
    Q = rng.uniform(-math.pi, math.pi, (50, robot.n))
    _, tips = chain.points(Q)
    fk = np.array([robot.fk(q) for q in Q])
    assert np.abs(tips[:, -1] - fk).max() <= 1e-12


def test_a_chain_that_ignores_the_prismatic_joint_disagrees_with_fk():
    """Broken variant: rp walked as if both joints were revolute is caught by the comparison."""
    robot = rrarm.Robot.load("rp")
    right = Chain.of(robot)
    wrong = Chain(("revolute", "revolute"), right.lengths, right.angles)
    q = np.array([0.3, 0.2])
    assert np.abs(right.points(q)[1][-1] - robot.fk(q)).max() <= 1e-12
    assert np.abs(wrong.points(q)[1][-1] - robot.fk(q)).max() > 1e-3


def test_lengths_follow_the_plants_parameters():
    robot = rrarm.Robot.load("rr")
    p = robot.with_parameters(L1=2.0).p
    _, tips = Chain.of(robot, p).points(np.zeros(2))
    np.testing.assert_allclose(tips, [[2.0, 0.0], [2.5, 0.0]], atol=1e-15)


def test_poses_worked_out_by_hand():
    # planar3 (L = 1, 0.8, 0.5) at q = (0, pi/2, -pi/2): along x, then up, then along x again.
    _, tips = Chain.of(rrarm.Robot.load("planar3")).points([0.0, math.pi / 2, -math.pi / 2])
    np.testing.assert_allclose(tips, [[1.0, 0.0], [1.0, 0.8], [1.5, 0.8]], atol=1e-15)
    # rp (L1 = 1, L2 = 0.5) pointing up, the second link slid out by 0.3 m beyond the first's tip.
    origins, tips = Chain.of(rrarm.Robot.load("rp")).points([math.pi / 2, 0.3])
    np.testing.assert_allclose(origins, [[0.0, 0.0], [0.0, 1.3]], atol=1e-15)
    np.testing.assert_allclose(tips, [[0.0, 1.0], [0.0, 1.8]], atol=1e-15)
    # A fixed angle turns the link (and the ones after it) without a joint coordinate.
    bent = Chain(("prismatic", "revolute"), (1.0, 1.0), (math.pi / 2, -math.pi / 2))
    np.testing.assert_allclose(bent.points([0.5, 0.0])[1], [[0.0, 1.5], [1.0, 1.5]], atol=1e-15)


def test_wrong_number_of_joints_is_refused():
    with pytest.raises(ValueError, match="3 columns"):
        Chain.of(rrarm.Robot.load("planar3")).points(np.zeros((4, 2)))


def test_frame_indices_are_bounded_and_keep_both_ends():
    assert list(frame_indices(5)) == [0, 1, 2, 3, 4]
    idx = frame_indices(40001)
    assert len(idx) == MAX_FRAMES and idx[0] == 0 and idx[-1] == 40000
    assert np.all(np.diff(idx) > 0)
    assert list(frame_indices(10, max_frames=3)) == [0, 4, 9]       # linspace 0, 4.5, 9 rounded (half to even)


def _run(n: int, robot, samples: int = 60):
    t = np.linspace(0.0, 1.0, samples)
    q = np.column_stack([0.5 * np.sin(2 * t + k) for k in range(n)])
    return SimpleNamespace(name=f"synthetic{n}", t=t, q=q, desired={"q_d": 0 * q}, p=np.zeros((samples, 0)),
                           meta={"plant": "rr_arm", "robot": robot})


class OneLink:
    """A robot-like object of one revolute link (no shipped robot has n = 1)."""
    name, n, joint_types, parameter_names = "one", 1, ("revolute",), ("L1",)
    parameters = {"L1": 0.7}


def _gif(path):
    data = path.read_bytes()
    assert data[:6] == GIF_MAGIC
    with Image.open(path) as im:
        return im.n_frames, im.size


@pytest.mark.parametrize("n, robot", [(2, "rr"), (3, "planar3"), (2, "rp")])
def test_gif_of_synthetic_runs(tmp_path, n, robot):
    run = _run(n, robot)
    path = write_animation(run, tmp_path / "a.gif")
    frames, size = _gif(path)
    assert frames == 60 and size == (360, 360)


def test_gif_of_one_link_through_a_chain_of_its_own(tmp_path, monkeypatch):
    from rrarm.analysis import animation, kinematics
    monkeypatch.setattr(kinematics, "fixed_angles", lambda robot: (0.0,))
    run = _run(1, None)
    frames, _ = _gif(animation.write_animation(run, tmp_path / "one.gif", robot=OneLink(), max_frames=10))
    assert frames == 10


def test_frames_differ_as_the_arm_moves(tmp_path):
    """Broken variant guard: a writer that repeated the first frame would give identical frames."""
    path = write_animation(_run(2, "rr"), tmp_path / "a.gif", max_frames=5)
    with Image.open(path) as im:
        seen = []
        for k in range(im.n_frames):
            im.seek(k)
            seen.append(np.asarray(im.convert("RGB")).copy())
    assert all(np.any(a != b) for a, b in zip(seen[:-1], seen[1:]))


def test_robot_of_reads_meta_and_falls_back_to_rr_for_arm_plants():
    q = np.zeros((3, 2))
    assert robot_of(SimpleNamespace(q=q, meta={"plant": "rr_arm"})).name == "rr"
    assert robot_of(SimpleNamespace(q=q, meta={"plant": "rr_arm", "robot": "rp"})).name == "rp"
    assert robot_of(SimpleNamespace(q=q, meta={"plant": "linear"})) is None
    assert robot_of(SimpleNamespace(q=q, meta={"plant": "rr_arm", "robot": "planar3"})) is None   # n mismatch
    with pytest.raises(ValueError, match="not an arm"):
        write_animation(SimpleNamespace(name="lin", t=np.zeros(3), q=q, meta={"plant": "linear"}), "/nonexistent.gif")


# -- frame rate against the motion, and the legend off the path ---------------------------------------
def test_a_long_periodic_run_is_not_strobed():
    t = np.arange(40001) * 0.01                      # 400 s, the paper's horizon
    period = 4.0                                     # eq. 23's faster sinusoid
    idx, starts = frame_plan(t, period)
    assert len(idx) <= MAX_FRAMES and idx[0] == 0 and idx[-1] == 40000
    assert np.all(np.diff(idx) > 0)
    inside = np.diff(idx)[np.diff(starts) == 0]      # frame spacing within a window
    assert np.all(inside * 0.01 <= period / 16 + 1e-12)
    # Broken variant, the frames spread evenly: 2 s apart, half the period -- a strobe.
    assert np.diff(frame_indices(40001))[0] * 0.01 > period / 4


def test_a_run_short_against_its_period_keeps_evenly_spread_frames():
    t = np.arange(1001) * 0.01                       # 10 s of a 4 s period: 200 frames are 0.05 s apart
    idx, starts = frame_plan(t, 4.0)
    assert list(idx) == list(frame_indices(1001)) and not starts.any()
    assert list(frame_plan(t, None)[0]) == list(frame_indices(1001))


@pytest.mark.parametrize("n, robot", [(2, "rr"), (3, "planar3")])
def test_the_legend_is_below_the_axes_not_over_the_path(n, robot):
    from rrarm.analysis.animation import chain_of, planar_figure
    run = _run(n, robot)
    R = rrarm.Robot.load(robot)
    idx = frame_indices(len(run.t))
    fig, canvas, render, artists = planar_figure(run, R, chain_of(run, R), idx)
    render(len(idx) - 1, idx[-1], len(idx))
    renderer = canvas.get_renderer()
    legend = artists["legend"].get_window_extent(renderer)
    axes = artists["axes"].get_window_extent(renderer)
    assert legend.y1 <= axes.y0                      # display coordinates: y up
