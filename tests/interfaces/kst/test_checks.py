"""The client's checks before sending: limits, reach (metres, not millimetres), speeds (m/s, not mm/s),
joint numbers and torque conditions, each refusing with a typed error that says what is allowed."""

from __future__ import annotations

import numpy as np
import pytest

import safecobot as sc
from safecobot import robots
from safecobot.errors import InputShapeError, InputValueError, JointLimitError, NonFiniteError
from safecobot.interfaces.kst import checks

M = robots.iiwa14()
Q = robots.HOME


def test_joint_targets_and_velocities_within_the_limits():
    q = checks.joint_target(M, Q, "target")
    np.testing.assert_array_equal(q, Q)
    assert q is not Q
    with pytest.raises(JointLimitError, match=r"target: joint 2 position .* nothing was sent"):
        checks.joint_target(M, Q + [0, 3.0, 0, 0, 0, 0, 0], "target")
    with pytest.raises(InputShapeError):
        checks.joint_target(M, Q[:6], "target")
    with pytest.raises(NonFiniteError):
        checks.joint_target(M, [np.nan] * 7, "target")
    np.testing.assert_array_equal(checks.joint_velocities(M, 0.9 * M.qd_max, "qd"), 0.9 * M.qd_max)
    with pytest.raises(JointLimitError, match=r"qd: joint 7 velocity .* exceeds the limit"):
        checks.joint_velocities(M, [0, 0, 0, 0, 0, 0, -1.01 * M.qd_max[6]], "qd")


def test_poses_within_reach_metres_not_millimetres():
    T = sc.kinematics.tcp_pose(M, Q)
    np.testing.assert_array_equal(checks.target_pose(M, T, "line target"), T)
    stretched = float(np.abs(M.d).sum() + np.abs(M.a).sum() + np.linalg.norm(M.tcp_offset[:3, 3]))
    assert checks.reach(M) == pytest.approx(stretched + checks.REACH_SLACK)
    mm = T.copy()
    mm[:3, 3] *= 1000.0
    with pytest.raises(InputValueError, match=r"line target: TCP position .* metres, not millimetres"):
        checks.target_pose(M, mm, "line target")
    bad = T.copy()
    bad[:3, :3] *= 2.0
    with pytest.raises(InputValueError, match="proper rotation"):
        checks.target_pose(M, bad, "line target")


@pytest.mark.parametrize("speed", [0.0, -0.1, 1.5, 50.0, float("nan"), float("inf")])
def test_cartesian_speeds_in_metres_per_second(speed):
    with pytest.raises(InputValueError, match=r"lin: Cartesian speed must lie in \(0, 1.0\] m/s"):
        checks.cart_speed(speed, "lin")


def test_relative_speeds_joint_numbers_and_conditions():
    assert checks.cart_speed(1.0, "lin") == 1.0 and checks.rel_speed(1, "ptp") == 1.0
    for rel in (0.0, 1.01, float("nan")):
        with pytest.raises(InputValueError, match=r"ptp: relative joint speed must lie in \(0, 1\]"):
            checks.rel_speed(rel, "ptp")
    assert checks.joint_number(1) == 0 and checks.joint_number(np.int64(7)) == 6
    for k in (0, 8, True, 2.0, "3"):
        with pytest.raises(InputValueError, match="joint number must be an int"):
            checks.joint_number(k)
    assert checks.torque_conditions({2: (-5.0, 5.0), 7: (-1, 1)}) == [(2, -5.0, 5.0), (7, -1, 1)]
    assert checks.torque_conditions([(1, -2, 2)]) == [(1, -2, 2)]
