"""Geometric paths: joint splines, Cartesian lines and arcs through IK."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, InputValueError, JointLimitError, NonFiniteError
from safecobot.planning import JointPath, arc_path, line_path

DOWN = np.diag([1.0, -1.0, -1.0])


def _pose(p):
    T = np.eye(4)
    T[:3, :3] = DOWN
    T[:3, 3] = p
    return T


def test_joint_path_derivatives():
    wp = np.array([[0.0, 0.1], [0.5, -0.2], [0.7, 0.4], [1.0, 0.0]])
    path = JointPath(wp)
    s = np.linspace(0, 1, 41)
    _q, qs, qss = path.evaluate(s)
    np.testing.assert_allclose(path(path.s_knots), wp, atol=1e-12)
    h = 1e-6
    sm = s[1:-1]
    fd = (path(sm + h) - path(sm - h)) / (2 * h)
    np.testing.assert_allclose(qs[1:-1], fd, atol=1e-6)
    fd2 = (path.evaluate(sm + h)[1] - path.evaluate(sm - h)[1]) / (2 * h)
    np.testing.assert_allclose(qss[1:-1], fd2, atol=1e-4)


def test_joint_path_errors():
    with pytest.raises(InputShapeError):
        JointPath(np.zeros((1, 3)))
    with pytest.raises(InputValueError, match=r"s must be strictly increasing, got s\[2\] = 0.5 after s\[1\] = 0.5"):
        JointPath(np.zeros((3, 2)), s=[0.0, 0.5, 0.5])
    with pytest.raises(InputValueError, match="bc_type must be 'not-a-knot', 'natural' or 'clamped', got 'periodic'"):
        JointPath(np.zeros((3, 2)), bc_type="periodic")
    with pytest.raises(NonFiniteError):
        JointPath([[0.0, np.nan], [1.0, 1.0]])
    m = sc.robots.iiwa14()
    with pytest.raises(JointLimitError):
        JointPath(np.stack([np.zeros(7), np.full(7, 3.0)]), model=m)
    path = JointPath(np.zeros((2, 7)) + [[0.0], [1.0]])
    with pytest.raises(InputValueError, match=r"s must lie in \[0, 1\]"):
        path.evaluate([1.5])
    with pytest.raises(InputShapeError, match="s must be 1-D"):
        path.evaluate(np.zeros((2, 2)))
    with pytest.raises(InputValueError, match="points must be an int >= 2"):
        path.grid(1)


def test_line_path_follows_line():
    m = sc.robots.iiwa14()
    q0 = sc.kinematics.inverse(m, _pose([0.5, -0.2, 0.4]), sc.robots.HOME, restarts=5).q
    path = line_path(m, _pose([0.5, -0.2, 0.4]), _pose([0.5, 0.0, 0.55]), q0, samples=15)
    assert path.s_end == pytest.approx(0.25)
    for s in np.linspace(0, path.s_end, 15):
        p = sc.kinematics.tcp_pose(m, path(s)[0])[:3, 3]
        want = np.array([0.5, -0.2, 0.4]) + s / 0.25 * np.array([0.0, 0.2, 0.15])
        assert np.linalg.norm(p - want) < 2e-3  # exact at the IK samples, spline in between


def test_arc_path_radius():
    m = sc.robots.iiwa14()
    start = _pose([0.6, 0.0, 0.4])
    q0 = sc.kinematics.inverse(m, start, sc.robots.HOME, restarts=5).q
    path = arc_path(m, start, [0.0, 0.0, 0.4], [0.0, 0.0, 1.0], 0.6, q0, samples=21)
    assert path.s_end == pytest.approx(0.36)
    for q in path(np.linspace(0, path.s_end, 9)):
        p = sc.kinematics.tcp_pose(m, q)[:3, 3]
        assert np.hypot(p[0], p[1]) == pytest.approx(0.6, abs=2e-3)
        assert p[2] == pytest.approx(0.4, abs=2e-3)
    with pytest.raises(InputValueError, match="no radius"):
        arc_path(m, start, [0.6, 0.0, 0.0], [0.0, 0.0, 1.0], 0.6, q0)
    with pytest.raises(InputValueError, match="axis must be a non-zero vector"):
        arc_path(m, start, [0.0, 0.0, 0.4], [0.0, 0.0, 0.0], 0.6, q0)
    with pytest.raises(InputValueError, match="angle must be non-zero"):
        arc_path(m, start, [0.0, 0.0, 0.4], [0.0, 0.0, 1.0], 0.0, q0)


def test_line_path_errors():
    m = sc.robots.iiwa14()
    T = _pose([0.5, 0.0, 0.4])
    with pytest.raises(InputValueError, match="same pose"):
        line_path(m, T, T, sc.robots.HOME)
    with pytest.raises(InputValueError, match="samples must be an int >= 2, got 1"):
        line_path(m, T, _pose([0.5, 0.1, 0.4]), sc.robots.HOME, samples=1)
