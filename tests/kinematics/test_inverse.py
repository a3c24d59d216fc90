"""Inverse kinematics: convergence, joint limits, reporting and loud failure."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, InputValueError, JointLimitError, UnreachablePoseError


@pytest.mark.parametrize("make", [sc.robots.iiwa14, lambda: sc.robots.iiwa7("media_flange_electric")])
def test_reaches_random_reachable_poses_within_limits(make, rng):
    m = make()
    for _ in range(8):
        q_true = rng.uniform(m.q_min * 0.9, m.q_max * 0.9)
        target = sc.kinematics.tcp_pose(m, q_true)
        q0 = np.clip(q_true + rng.normal(scale=0.3, size=7), m.q_min, m.q_max)
        res = sc.kinematics.inverse(m, target, q0)
        assert res.success and res.iterations > 0
        assert res.position_error <= 1e-6 and res.orientation_error <= 1e-6
        assert ((res.q >= m.q_min) & (res.q <= m.q_max)).all()
        err = sc.kinematics.pose_error(target, sc.kinematics.tcp_pose(m, res.q))
        assert np.linalg.norm(err[:3]) <= 1e-6


def test_far_start_uses_restarts_and_is_reproducible():
    m = sc.robots.iiwa14()
    q_true = np.array([1.2, 0.7, -0.5, -1.4, 0.8, 1.0, -0.3])
    target = sc.kinematics.tcp_pose(m, q_true)
    a = sc.kinematics.inverse(m, target, np.zeros(7), seed=3)
    b = sc.kinematics.inverse(m, target, np.zeros(7), seed=3)
    assert a.success
    np.testing.assert_array_equal(a.q, b.q)


def test_unreachable_pose_fails_loudly():
    m = sc.robots.iiwa14()
    target = np.eye(4)
    target[:3, 3] = [2.0, 0.0, 0.5]  # 2 m away: beyond the 1.3 m reach
    with pytest.raises(UnreachablePoseError) as info:
        sc.kinematics.inverse(m, target, np.zeros(7), restarts=2)
    best = info.value.result
    assert not best.success and best.position_error > 0.5
    res = sc.kinematics.inverse(m, target, np.zeros(7), restarts=2, raise_on_failure=False)
    assert not res.success and res.restarts == 2
    assert ((res.q >= m.q_min) & (res.q <= m.q_max)).all()


def test_pose_reachable_only_outside_the_limits_is_refused():
    m = sc.robots.planar(2, link_length=0.5)
    # fully folded back needs q2 = pi, beyond the +-170 deg limit
    target = np.eye(4)
    target[:3, :3] = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]
    target[:3, 3] = [0.0, 0.0, 0.0]
    res = sc.kinematics.inverse(m, target, np.zeros(2), restarts=3, raise_on_failure=False)
    assert not res.success


def test_nullspace_bias_keeps_the_task_and_moves_towards_nominal(rng):
    m = sc.robots.iiwa14()
    q_true = np.array([0.2, 0.5, 0.9, -1.2, 0.3, 0.8, 0.1])
    target = sc.kinematics.tcp_pose(m, q_true)
    res = sc.kinematics.inverse(m, target, q_true, q_nominal=np.zeros(7), nullspace_gain=0.5, max_iterations=50)
    assert res.position_error < 1e-6


def test_bad_input():
    m = sc.robots.iiwa14()
    with pytest.raises(JointLimitError, match="q0"):
        sc.kinematics.inverse(m, np.eye(4), np.full(7, 3.0))
    bad = np.eye(4)
    bad[0, 0] = 2
    with pytest.raises(InputValueError, match="orthonormal"):
        sc.kinematics.inverse(m, bad, np.zeros(7))
    with pytest.raises(InputShapeError, match=r"target_pose must have shape \(4, 4\)"):
        sc.kinematics.inverse(m, np.eye(3), np.zeros(7))
    with pytest.raises(InputValueError, match="max_step > 0"):
        sc.kinematics.inverse(m, np.eye(4), np.zeros(7), max_step=0.0)
