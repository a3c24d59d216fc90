"""Null-space projector (eq. 2.10)."""

import numpy as np

import safecobot as sc
from safecobot.kinematics import null_space_projector


def test_projector_properties_on_the_iiwa(rng):
    m = sc.robots.iiwa14()
    for _ in range(5):
        q = rng.uniform(m.q_min, m.q_max)
        J = sc.kinematics.jacobian(m, q)
        N = null_space_projector(J)
        np.testing.assert_allclose(J @ N, 0.0, atol=1e-12)
        np.testing.assert_allclose(N @ N, N, atol=1e-12)
        np.testing.assert_allclose(N, N.T, atol=1e-15)
        assert np.trace(N) == np.round(np.trace(N)) or abs(np.trace(N) - 1.0) < 1e-9  # rank 1 for 7-DoF
        np.testing.assert_allclose(N, np.eye(7) - J.T @ np.linalg.solve(J @ J.T, J), atol=1e-9)


def test_null_space_motion_keeps_the_tcp_still(rng):
    m = sc.robots.iiwa14()
    q = sc.robots.HOME.copy()
    T0 = sc.kinematics.tcp_pose(m, q)
    qc = np.array([1.0, 0, 1.0, 0, 1.0, 0, 1.0]) * 3e-3
    for _ in range(200):  # integrate a self-motion in small steps
        N = null_space_projector(sc.kinematics.jacobian(m, q))
        q = q + N @ qc
    assert np.abs(q - sc.robots.HOME).max() > 0.05
    np.testing.assert_allclose(sc.kinematics.tcp_pose(m, q), T0, atol=1e-4)
