"""Joint position / velocity limits and the EEF cap (control.limits), against numpy and random inputs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import safecobot as sc
from safecobot.control.limits import LIMIT_EEF, LIMIT_POSITION, LIMIT_VELOCITY, apply_limits, joint_velocity_bounds

M = sc.robots.iiwa14()
ZONE, DT = 0.1, 0.001


def test_velocity_scaling_keeps_direction():
    q = np.zeros(M.n)
    qd = M.qd_max * np.array([3.0, -1.0, 0.5, 0.2, 0.0, 0.1, -0.4])
    out, flags, scale = apply_limits(qd, q, M.q_min, M.q_max, M.qd_max, ZONE)
    assert flags == LIMIT_VELOCITY and scale == 1 / 3
    np.testing.assert_allclose(out, qd / 3)
    assert np.all(np.abs(out) <= M.qd_max)


def test_bounds_slow_down_linearly_in_the_zone():
    q = M.q_max - np.array([0.2, 0.1, 0.05, 0.0, -0.01, 0.05, 0.099])
    lo, hi = joint_velocity_bounds(q, M.q_min, M.q_max, M.qd_max, ZONE)
    want = M.qd_max * np.clip((M.q_max - q) / ZONE, 0, 1)
    np.testing.assert_allclose(hi, want)
    np.testing.assert_allclose(lo, -M.qd_max)
    assert hi[3] == 0.0 and hi[4] == 0.0  # at and beyond the limit: no further outwards


def test_position_clip_and_eef_cap_flags():
    q = M.q_max - 0.01
    out, flags, _ = apply_limits(np.full(M.n, 0.5), q, M.q_min, M.q_max, M.qd_max, ZONE)
    assert flags == LIMIT_POSITION and np.all(out <= M.qd_max * 0.1 + 1e-15)
    J = sc.kinematics.jacobian(M, np.zeros(M.n))[:3]
    qd = np.linalg.pinv(J) @ np.array([1.0, 0.0, 0.0])  # 1 m/s at the TCP
    out, flags, scale = apply_limits(qd, np.zeros(M.n), M.q_min, M.q_max, M.qd_max, ZONE, J, 0.5)
    assert flags & LIMIT_EEF and np.linalg.norm(J @ out) <= 0.5 + 1e-12
    np.testing.assert_allclose(out, qd * scale)


joint_q = st.lists(st.floats(-1.05, 1.05), min_size=7, max_size=7)  # fractions of the limit, some outside
joint_v = st.lists(st.floats(-10.0, 10.0), min_size=7, max_size=7)


@settings(max_examples=300, deadline=None)
@given(joint_q, joint_v, st.floats(0.05, 2.0))
def test_limits_never_violated(qf, vf, v_max):
    q = np.array(qf) * M.q_max
    qd = np.array(vf) * M.qd_max
    J = sc.kinematics.jacobian(M, q)[:3]
    out, _, _ = apply_limits(qd, q, M.q_min, M.q_max, M.qd_max, ZONE, J, v_max)
    assert np.all(np.isfinite(out))
    assert np.all(np.abs(out) <= M.qd_max * (1 + 1e-12))
    assert np.linalg.norm(J @ out) <= v_max * (1 + 1e-9)
    nxt = q + out * DT
    inside = (q >= M.q_min) & (q <= M.q_max)
    assert np.all(nxt[inside] <= M.q_max[inside]) and np.all(nxt[inside] >= M.q_min[inside])
    assert np.all(out[q > M.q_max] <= 0) and np.all(out[q < M.q_min] >= 0)  # outside: only back
