"""Motion generation: jerk-limited joint PTP, Cartesian lines and circles, geometry of arcs and ellipses."""

from __future__ import annotations

import math

import numpy as np
import pytest

import safecobot as sc
from safecobot import robots
from safecobot.errors import InputShapeError, InputValueError, JointLimitError, UnreachablePoseError
from safecobot.interfaces.kst import motion

M = robots.iiwa14()
Q = robots.HOME


def _derivatives(traj, dt=1e-3):
    t = np.arange(0.0, traj.duration + dt, dt)
    q = np.array([traj.sample(x) for x in t])
    return t, q, np.diff(q, axis=0) / dt


def test_joint_ptp_respects_speed_and_is_synchronized():
    q1 = Q + np.array([0.8, -0.3, 0.5, 0.6, -0.4, 0.2, 1.0])
    traj = motion.plan_joint_ptp(M, Q, q1, 0.5)
    _t, q, qd = _derivatives(traj)
    np.testing.assert_allclose(q[0], Q, atol=1e-12)
    np.testing.assert_allclose(q[-1], q1, atol=1e-9)
    assert np.all(np.abs(qd) <= 0.5 * M.qd_max * (1 + 1e-3))
    # synchronized: every joint's progress fraction is the same along the motion
    frac = (q - Q) / (q1 - Q)
    np.testing.assert_allclose(frac, frac[:, :1] * np.ones((1, 7)), atol=1e-6)
    assert 1.0 < traj.duration < 10.0


def test_slower_ptp_takes_longer_and_limits_are_checked():
    q1 = Q + 0.5
    assert motion.plan_joint_ptp(M, Q, q1, 0.2).duration > motion.plan_joint_ptp(M, Q, q1, 0.8).duration
    with pytest.raises(JointLimitError):
        motion.plan_joint_ptp(M, Q, np.full(7, 3.0), 0.5)
    with pytest.raises(InputValueError, match="relative joint speed"):
        motion.plan_joint_ptp(M, Q, q1, 0.0)


def test_stop_profile_brings_the_velocity_to_zero():
    qd = 0.5 * M.qd_max
    traj = motion.plan_stop(M, Q, qd)
    _t, _q, v = _derivatives(traj)
    np.testing.assert_allclose(v[0], qd, rtol=0.05)
    assert np.abs(v[-1]).max() < 1e-2
    assert traj.duration < 1.0


def test_line_is_straight_and_within_the_speed_limits():
    T0 = sc.kinematics.tcp_pose(M, Q)
    T1 = T0.copy()
    T1[:3, 3] += (0.1, 0.05, -0.1)
    traj = motion.plan_line(M, Q, T1, 0.2)
    _t, q, qd = _derivatives(traj)
    p = np.array([sc.kinematics.tcp_pose(M, x)[:3, 3] for x in q[::20]])
    d = (T1[:3, 3] - T0[:3, 3]) / np.linalg.norm(T1[:3, 3] - T0[:3, 3])
    off = (p - T0[:3, 3]) - np.outer((p - T0[:3, 3]) @ d, d)
    assert np.abs(off).max() < 1e-6
    speeds = np.linalg.norm(np.diff(p, axis=0), axis=1) / 0.02
    assert speeds.max() < 0.2 * 1.02
    assert np.all(np.abs(qd) <= M.qd_max)
    np.testing.assert_allclose(sc.kinematics.tcp_pose(M, traj.target), T1, atol=1e-6)


def test_line_with_rotation_interpolates_orientation():
    T0 = sc.kinematics.tcp_pose(M, Q)
    T1 = T0.copy()
    T1[:3, :3] = motion.axis_rotation([0, 0, 1], 0.5) @ T0[:3, :3]
    traj = motion.plan_line(M, Q, T1, 0.1)
    np.testing.assert_allclose(sc.kinematics.tcp_pose(M, traj.target), T1, atol=1e-6)
    assert traj.duration > 0.5 / motion.ROT_SPEED


def test_unreachable_lines_are_refused():
    T = sc.kinematics.tcp_pose(M, Q)
    far = T.copy()
    far[:3, 3] = (3.0, 0.0, 0.5)
    with pytest.raises(UnreachablePoseError):
        motion.plan_line(M, Q, far, 0.1)
    with pytest.raises(InputValueError, match="m/s"):
        motion.plan_line(M, Q, T, 30.0)  # mm/s by mistake
    with pytest.raises(UnreachablePoseError):
        motion.line_duration(M, Q, far, 0.1)


def test_circle_through_three_points():
    c, r, n, phi = motion.circle_through([1, 0, 0], [0, 1, 0], [-1, 0, 0])
    np.testing.assert_allclose(c, 0, atol=1e-12)
    assert r == pytest.approx(1.0) and phi == pytest.approx(math.pi)
    np.testing.assert_allclose(n, [0, 0, 1])
    c, r, n, phi = motion.circle_through([1, 0, 0], [0, -1, 0], [0, 1, 0])  # the long way round
    assert phi == pytest.approx(1.5 * math.pi)
    with pytest.raises(InputShapeError):
        motion.circle_through([0, 0, 0], [1, 1, 1], [2, 2, 2])


def test_planned_circle_passes_the_via_point():
    T0 = sc.kinematics.tcp_pose(M, Q)
    via, end = T0.copy(), T0.copy()
    via[:3, 3] += (0.05, 0.05, 0)
    end[:3, 3] += (0.1, 0, 0)
    traj = motion.plan_circle(M, Q, via, end, 0.1)
    p = np.array([sc.kinematics.tcp_pose(M, q)[:3, 3] for q in traj.qs[::5]])
    centre = T0[:3, 3] + (0.05, 0, 0)
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 0.05, atol=1e-6)
    assert np.linalg.norm(p - via[:3, 3], axis=1).min() < 1e-3


def test_arc_frames_and_ellipse_geometry():
    T0 = np.eye(4)
    T0[:3, 3] = (0.5, 0.0, 0.4)
    via, end = motion.arc_frames(T0, math.pi / 2, [0.4, 0.0, 0.4], [0, 0, 1])
    np.testing.assert_allclose(end[:3, 3], (0.4, 0.1, 0.4), atol=1e-12)
    np.testing.assert_allclose(via[:3, :3], np.eye(3))
    with pytest.raises(InputValueError, match="arc angle"):
        motion.arc_frames(T0, 0.0, [0, 0, 0], [0, 0, 1])
    poses = motion.ellipse_poses(T0, (0.05, 0.02), "xz", 0.1, 0.004)
    p = np.array([T[:3, 3] for T in poses])
    u, w = (p[:, 0] - 0.45) / 0.05, (p[:, 2] - 0.4) / 0.02
    np.testing.assert_allclose(u**2 + w**2, 1.0, atol=1e-9)
    np.testing.assert_allclose(p[-1], T0[:3, 3], atol=1e-9)
    with pytest.raises(InputValueError, match="semi-axes"):
        motion.ellipse_poses(T0, (0.05, -1), "xy", 0.1, 0.004)
    with pytest.raises(InputValueError, match="plane must be one of"):
        motion.ellipse_poses(T0, (0.05, 0.02), "xw", 0.1, 0.004)


def test_track_poses_refuses_too_fast_paths():
    T0 = sc.kinematics.tcp_pose(M, Q)
    poses = []
    for k in range(1, 20):
        T = T0.copy()
        T[2, 3] -= 0.01 * k  # 10 m/s at 1 ms
        poses.append(T)
    with pytest.raises(JointLimitError):
        motion.track_poses(M, Q, poses, 1e-3)


def test_nominal_durations_are_the_planners_durations_without_inverse_kinematics():
    """line_duration / circle_duration: the profile plan_line / plan_circle play where no joint needs
    slowing down (the planned trajectory is that profile sampled every dt)."""
    T0 = sc.kinematics.tcp_pose(M, Q)
    T1 = T0.copy()
    T1[:3, 3] += (0.03, -0.02, -0.04)
    for speed in (0.05, 0.2):
        assert motion.line_duration(M, Q, T1, speed) == pytest.approx(
            motion.plan_line(M, Q, T1, speed).duration, abs=1e-3
        )
    via, end = T0.copy(), T0.copy()
    via[:3, 3] += (0.05, 0.05, 0)
    end[:3, 3] += (0.1, 0, 0)
    assert motion.circle_duration(M, Q, via, end, 0.1) == pytest.approx(
        motion.plan_circle(M, Q, via, end, 0.1).duration, abs=1e-3
    )
    # a quarter circle of radius 5 cm at 0.1 m/s: at least its length over the speed, at most a second more
    assert 0.05 * math.pi / 0.1 < motion.circle_duration(M, Q, via, end, 0.1) < 0.05 * math.pi / 0.1 + 1.0
    assert motion.line_duration(M, Q, T0, 0.1) == 0.0  # nowhere to go
    with pytest.raises(InputShapeError):
        motion.circle_duration(M, Q, T1, T1, 0.1)  # start, via and end do not make a circle


def test_a_profile_ruckig_fails_on_numerically_is_planned_slightly_slower():
    """Ruckig 0.x raises on this 1-D input (a 2 cm line at 0.2 m/s: v = 10, a = 50, j = 500 /s^n, as
    computed); the retry with limits 1e-9 smaller plans it, 1e-9 relative slower."""
    duration, s_of = motion.path_profile((9.999999999999995, 49.99999999999997, 499.9999999999997))
    assert duration == pytest.approx(0.4, rel=1e-6)
    assert s_of(0.0) == 0.0 and s_of(duration) == 1.0 and 0.0 < s_of(0.2) < 1.0
    T0 = sc.kinematics.tcp_pose(M, Q)
    T1 = T0.copy()
    T1[:3, 3] += T0[:3, 2] * 0.02
    assert motion.line_duration(M, Q, T1, 0.2) == pytest.approx(0.4, abs=0.01)


def test_relative_targets_in_the_base_and_the_tool_frame():
    T0 = sc.kinematics.tcp_pose(M, Q)
    d = np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(motion.relative_target(T0, d, "base")[:3, 3], T0[:3, 3] + d)
    np.testing.assert_allclose(motion.relative_target(T0, d, "tool")[:3, 3], T0[:3, 3] + T0[:3, :3] @ d)
    np.testing.assert_array_equal(motion.relative_target(T0, d, "tool")[:3, :3], T0[:3, :3])
    with pytest.raises(InputValueError, match="frame must be"):
        motion.relative_target(T0, d, "world")


def test_a_sampled_trajectory_just_before_its_end_is_its_last_sample():
    qs = np.arange(10.0).reshape(10, 1)
    traj = motion.SampledTrajectory(qs, 1e-3)  # duration 9 x 1e-3 = 0.009000000000000001 s
    t = np.nextafter(traj.duration, 0.0)  # 0.009: t < duration, but t / dt = 9.0, the last index
    assert t < traj.duration and int(t / 1e-3) == 9
    np.testing.assert_allclose(traj.sample(t), [9.0])
    np.testing.assert_allclose(traj.sample(0.0045), [4.5])
