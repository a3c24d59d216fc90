"""PlanarWorld: the planar arm among circles, its packed layout, its kinematics and its checks."""

import numpy as np
import pytest

from safecobot import kinematics
from safecobot.control.newton import PlanarWorld
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError

OBSTACLES = np.array([[0.3, 1.0, 0.05], [-0.4, 0.6, 0.07]])


def _world(**kw):
    args = {"n": 6, "link_length": 0.2, "link_radius": 0.01, "obstacles": OBSTACLES, "goal": (0.5, 0.5)}
    args.update(kw)
    return PlanarWorld(q0=np.r_[np.pi / 2, np.zeros(args["n"] - 1)], **args)


def test_packed_layout_is_the_kernels_and_read_only():
    w = _world()
    np.testing.assert_array_equal(w.packed, [6, 0.2, 0.01, 2, 0.5, 0.5, *OBSTACLES.ravel()])
    assert w.m == 2 and not w.packed.flags.writeable
    with pytest.raises(ValueError):
        w.packed[0] = 7.0


def test_points_match_the_robot_model_kinematics():
    w = _world()
    q = np.array([1.2, -0.3, 0.4, 0.9, -1.1, 0.2])
    frames = kinematics.link_frames(w.model(), q)
    np.testing.assert_allclose(w.points(q)[:-1], frames[:, :2, 3], atol=1e-12)
    np.testing.assert_allclose(w.points(q)[-1], kinematics.tcp_pose(w.model(), q)[:2, 3], atol=1e-12)
    np.testing.assert_allclose(w.points(w.q0)[-1], [0.0, 1.2], atol=1e-12)  # straight up: 6 x 0.2 m
    np.testing.assert_allclose(w.points(list(q)), w.points(q))


def test_bad_worlds_and_bad_configurations_raise():
    with pytest.raises(InputValueError, match="circle radii"):
        _world(obstacles=[[1.0, 1.0, 0.0]])
    with pytest.raises(InputValueError, match="n must be an integer >= 2"):
        PlanarWorld(1, 0.2, 0.01, OBSTACLES, (0.5, 0.5), [0.0])
    with pytest.raises(InputValueError, match="link_length > 0"):
        _world(link_length=0.0)
    with pytest.raises(InputShapeError, match=r"obstacles must have shape \(any, 3\)"):
        _world(obstacles=np.zeros((2, 2)))
    with pytest.raises(NonFiniteError, match="goal"):
        _world(goal=(np.nan, 0.0))
    with pytest.raises(InputShapeError, match=r"q0 must have shape \(6,\)"):
        PlanarWorld(6, 0.2, 0.01, OBSTACLES, (0.5, 0.5), np.zeros(3))
    w = _world()
    with pytest.raises(InputShapeError, match=r"q must have shape \(6,\)"):
        w.points(np.zeros(5))
    with pytest.raises(NonFiniteError, match="q holds NaN"):
        w.points(np.full(6, np.nan))
