"""The fail-safe braking stays on its path within the joint limits, and its swept capsules cover it."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.dynamics import inverse_dynamics
from safecobot.errors import ConfigurationError, InputShapeError, NonFiniteError
from safecobot.kinematics import capsule_table
from safecobot.robots.iiwa import HOME, iiwa14
from safecobot.safety import BrakingConfig, braking_trajectory, swept_capsules, swept_reach

MODEL = iiwa14()
UNIT = st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7)


def _state(qf, vf, scale=1.0):
    """A position inside the limits and a velocity within qd_max from unit draws."""
    q = 0.5 * (MODEL.q_min + MODEL.q_max) + 0.95 * 0.5 * (MODEL.q_max - MODEL.q_min) * np.asarray(qf)
    return q, scale * MODEL.qd_max * np.asarray(vf)


def _point_segment(x, p, u):
    """Distance of point x to segment p-u (oracle)."""
    d = u - p
    t = 0.0 if d @ d == 0.0 else np.clip((x - p) @ d / (d @ d), 0.0, 1.0)
    return float(np.linalg.norm(x - p - t * d))


def _contains(big, small):
    """Capsule ``big`` (7,) contains capsule ``small`` (7,): both axis ends within R - r of big's axis."""
    p, u = big[:3], big[3:6]
    return all(_point_segment(x, p, u) + small[6] <= big[6] + 1e-12 for x in (small[:3], small[3:6]))


def test_standing_still_gives_a_zero_length_trajectory():
    b = braking_trajectory(MODEL, HOME, np.zeros(7))
    assert b.stop_time == 0.0 and b.feasible
    assert b.q.shape == (20, 7) and np.array_equal(b.q, np.repeat(HOME[None], 20, 0))
    assert not b.qd.any() and not b.times.any()


def test_the_s_curve_ends_at_rest_after_half_its_time_of_path():
    qd = 0.5 * MODEL.qd_max
    b = braking_trajectory(MODEL, HOME, qd)
    assert b.feasible
    # A = a_max / |qd| = 1 / (0.5 * 0.4 s), J = A / 0.05 s: T = 1/A + A/J
    assert b.deceleration == pytest.approx(5.0) and b.jerk == pytest.approx(100.0)
    assert b.stop_time == pytest.approx(1 / 5 + 5 / 100)
    assert b.path_position(b.stop_time) == pytest.approx(b.stop_time / 2)
    assert b.path_speed(0.0) == 1.0 and b.path_speed(b.stop_time) == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(b.q[-1], HOME + b.stop_time / 2 * qd)
    assert np.allclose(b.qd[0], qd) and np.allclose(b.qd[-1], 0.0, atol=1e-12)
    # the direction of motion is kept: every velocity sample is a non-negative multiple of qd
    ratio = b.qd / qd
    assert np.allclose(ratio, ratio[:, :1]) and np.all(np.diff(ratio[:, 0]) <= 1e-15)


@settings(max_examples=40, deadline=None)
@given(UNIT, UNIT)
def test_samples_stay_within_position_velocity_acceleration_and_torque_limits(qf, vf):
    q, qd = _state(qf, vf)
    b = braking_trajectory(MODEL, q, qd)
    a_max, j_max = BrakingConfig().limits(MODEL)
    if not b.feasible:
        assert "limit" in b.reason or "tau_max" in b.reason
        return
    assert np.all(b.q >= MODEL.q_min - 1e-12) and np.all(b.q <= MODEL.q_max + 1e-12)
    assert np.all(np.abs(b.qd) <= np.abs(qd) + 1e-12)
    if b.stop_time == 0.0:
        return
    # acceleration and jerk from dense differences of the profile
    t = np.linspace(0.0, b.stop_time, 400)
    sigma = np.array([b.path_speed(x) for x in t])
    acc = np.abs(np.diff(sigma) / np.diff(t))[:, None] * np.abs(qd)[None, :]
    assert np.all(acc <= a_max * (1 + 1e-9))
    jerk = np.abs(np.diff(np.diff(sigma) / np.diff(t)) / np.diff(t)[1:])[:, None] * np.abs(qd)[None, :]
    assert np.all(jerk <= j_max * (1 + 1e-6))
    for j in range(b.times.shape[0]):
        dv = (b.path_speed(b.times[j] + 1e-7) - b.path_speed(max(b.times[j] - 1e-7, 0.0))) / (
            b.times[j] + 1e-7 - max(b.times[j] - 1e-7, 0.0)
        )
        tau = inverse_dynamics(MODEL, b.q[j], b.qd[j], dv * qd)
        assert np.all(np.abs(tau) <= MODEL.tau_max * (1 + 1e-3))


def test_stop_time_grows_with_speed():
    direction = np.array([0.3, -0.8, 0.5, 1.0, -0.2, 0.6, 0.9])
    times = [braking_trajectory(MODEL, HOME, f * direction).stop_time for f in (0.05, 0.1, 0.3, 0.6, 1.0)]
    assert all(b > a for a, b in itertools.pairwise(times))


def test_a_stop_that_would_cross_a_joint_limit_is_infeasible():
    q = HOME.copy()
    q[0] = MODEL.q_max[0] - 0.01
    qd = np.zeros(7)
    qd[0] = MODEL.qd_max[0]  # needs qd_max * T / 2 = 0.6 rad of path
    b = braking_trajectory(MODEL, q, qd)
    assert not b.feasible and "position limit" in b.reason
    qd[0] = -MODEL.qd_max[0]  # away from the limit: fine
    assert braking_trajectory(MODEL, q, qd).feasible


def test_a_start_above_the_speed_limits_is_infeasible():
    qd = np.zeros(7)
    qd[3] = 1.01 * MODEL.qd_max[3]
    b = braking_trajectory(MODEL, HOME, qd)
    assert not b.feasible and "joint 4" in b.reason and "qd_max" in b.reason
    assert b.path_position(0.1) == 0.0 and b.stop_time == np.inf
    qd[3] = MODEL.qd_max[3]  # at the limit is fine
    assert braking_trajectory(MODEL, HOME, qd).feasible


def test_the_deceleration_is_lowered_until_the_torques_fit():
    """A 10 ms stop from full speed needs far more torque than the drives have."""
    harsh = BrakingConfig(stop_time=0.01, jerk_time=0.001, torque_retries=20)
    qd = 0.8 * MODEL.qd_max
    b = braking_trajectory(MODEL, HOME, qd, harsh)
    unconstrained = 1.0 / (0.8 * 0.01)
    assert b.feasible and b.deceleration < unconstrained
    rigid = braking_trajectory(MODEL, HOME, qd, BrakingConfig(stop_time=0.01, jerk_time=0.001, torque_retries=0))
    assert not rigid.feasible and "tau_max" in rigid.reason


@settings(max_examples=25, deadline=None)
@given(UNIT, UNIT, st.floats(0.05, 1.0))
def test_the_swept_capsule_contains_the_robot_between_samples(qf, vf, scale):
    q, qd = _state(qf, vf, scale)
    b = braking_trajectory(MODEL, q, qd, BrakingConfig(samples=6))
    sweep = swept_capsules(MODEL, b.q)
    assert sweep.shape == (6, 4, 7)
    assert np.array_equal(sweep[-1], capsule_table(MODEL, b.q[-1]))
    for j in range(5):
        for t in np.linspace(b.times[j], b.times[j + 1], 12):
            caps = capsule_table(MODEL, q + b.path_position(t) * qd)
            assert all(_contains(sweep[j, c], caps[c]) for c in range(4))


def test_the_reach_bounds_follow_the_chain():
    R = swept_reach(MODEL)
    assert R.shape == (4, 7)
    assert not R[0].any()  # the base column turns about its own axis
    assert R[1, :2] == pytest.approx([0.42, 0.42]) and not R[1, 2:].any()  # upper arm: shoulder to elbow
    assert not R[3, 6]  # the wrist capsule lies on axis 7 (no tool)


def test_bad_settings_name_the_parameter():
    with pytest.raises(ConfigurationError, match="stop_time"):
        BrakingConfig(stop_time=0.0)
    with pytest.raises(ConfigurationError, match="samples"):
        BrakingConfig(samples=1)
    with pytest.raises(ConfigurationError, match=r"a_max\[2\]"):
        BrakingConfig(a_max=(1.0, 1.0, 0.0, 1, 1, 1, 1))
    with pytest.raises(ConfigurationError, match="7 values"):
        BrakingConfig(a_max=(1.0, 2.0)).limits(MODEL)
    with pytest.raises(ConfigurationError, match="torque_backoff"):
        BrakingConfig(torque_backoff=1.0)


def test_bad_inputs_are_typed_errors():
    with pytest.raises(NonFiniteError):
        braking_trajectory(MODEL, HOME, [np.nan, 0, 0, 0, 0, 0, 0])
    with pytest.raises(InputShapeError):
        braking_trajectory(MODEL, HOME, np.zeros(6))
    with pytest.raises(InputShapeError):
        swept_capsules(MODEL, np.zeros((3, 6)))


@settings(max_examples=20, deadline=None)
@given(UNIT, st.floats(0.05, 1.0))
def test_the_path_at_any_instant_matches_the_samples(vf, scale):
    """path_position / path_speed (scalar, used every braking cycle) give the sampled positions
    and velocities at the sample instants, and clip to the ends outside [0, T]."""
    qd = scale * MODEL.qd_max * np.asarray(vf)
    b = braking_trajectory(MODEL, HOME, qd)
    if not b.feasible or b.stop_time == 0.0:
        return
    for j, t in enumerate(b.times):
        np.testing.assert_allclose(HOME + b.path_position(t) * qd, b.q[j], rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.path_speed(t) * qd, b.qd[j], rtol=0, atol=1e-12)
    assert b.path_position(-1.0) == 0.0 and b.path_speed(-1.0) == 1.0
    assert b.path_position(b.stop_time + 1.0) == pytest.approx(b.stop_time / 2)
