"""The 3-D stick figure of a spatial run (rrarm.analysis.animation.spatial_figure): the polyline drawn
at a frame passes through the joint and link frame origins of the manifest's transforms, composed
here from A_i, the axis rotation (SciPy) and B_i, and ends at Robot.fk; the GIF is written and its
frames move; a planar arm keeps its 2-D axes."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation

import rrarm
from rrarm.analysis.animation import spatial_figure, write_animation
from rrarm.analysis.kinematics import Chain, SpatialChain


def _run(robot, samples=30):
    t = np.linspace(0, 1, samples)
    rng = np.random.default_rng(3)
    q = rng.uniform(-1.5, 1.5, robot.n) + np.outer(np.sin(2 * np.pi * t), rng.uniform(-1, 1, robot.n))
    x_d = np.array([robot.fk(qk) for qk in q])
    return SimpleNamespace(name="spatial", t=t, q=q, desired={"x_d": x_d}, p=np.zeros((samples, 0)),
                           meta={"plant": "arm", "robot": robot.name})


def _origins(robot, q):
    """Joint frame and link frame origins, T_i = T_{i-1} A_i Rot(axis_i, q_i) B_i (revolute joints)."""
    T, pts = np.eye(4), [np.zeros(3)]
    for j, qi in zip(robot.manifest["spatial"]["joints"], q):
        assert j["type"] == "revolute"
        T = T @ np.array(j["A"])
        pts.append(T[:3, 3])
        M = np.eye(4)
        M[:3, :3] = Rotation.from_rotvec(qi * np.array(j["axis"])).as_matrix()
        T = T @ M @ np.array(j["B"])
        pts.append(T[:3, 3])
    return np.array(pts), T


@pytest.mark.parametrize("name", ["elbow3", "puma560"])
def test_the_figures_points_are_the_manifests_frames_and_end_at_fk(name):
    robot = rrarm.Robot.load(name)
    result = _run(robot)
    chain = Chain.of(robot)
    assert isinstance(chain, SpatialChain)
    idx = np.arange(len(result.t))
    fig, _, render, artists = spatial_figure(result, robot, chain, idx)
    assert artists["axes"].name == "3d"
    for f in (0, 11, 29):
        render(f, f, f + 1)
        drawn = np.column_stack(artists["chain"].get_data_3d())
        expected, T = _origins(robot, result.q[f])
        np.testing.assert_allclose(drawn, expected, atol=1e-12)
        np.testing.assert_allclose(drawn[-1], robot.fk(result.q[f]), atol=1e-12)
        np.testing.assert_allclose(T, robot.pose(result.q[f]), atol=1e-12)
        np.testing.assert_allclose(np.column_stack(artists["joints"].get_data_3d()), expected[1::2], atol=1e-12)
    fig.clear()


def test_spatial_gif_is_written_and_moves(tmp_path):
    robot = rrarm.Robot.load("elbow3")
    path = write_animation(_run(robot), tmp_path / "a.gif", robot=robot)
    with Image.open(path) as im:
        assert im.n_frames == 30
        im.seek(0)
        first = np.array(im.convert("RGB"))
        im.seek(29)
        last = np.array(im.convert("RGB"))
    assert (first != last).any()


def test_planar_arms_keep_the_plane():
    robot = rrarm.Robot.load("planar3")
    assert type(Chain.of(robot)) is Chain
