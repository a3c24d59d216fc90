"""The joint-level baseline: admittance on the external joint torques."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.control.handguide import JointAdmittanceConfig, JointAdmittanceHandGuiding
from safecobot.errors import ConfigurationError, InputShapeError, NonFiniteError


def test_a_torque_moves_its_joint_at_torque_over_damping():
    m = sc.robots.iiwa14()
    c = JointAdmittanceHandGuiding(m)
    q = sc.robots.HOME.copy()
    tau = np.zeros(7)
    tau[0] = 10.3  # 10 N m after the 0.3 N m dead zone
    for _ in range(1000):
        q, info = c.step(q, tau)
    assert info.qd[0] == pytest.approx(10.0 / 80.0, rel=1e-3)
    assert np.abs(info.qd[1:]).max() == 0.0


def test_dead_zone_limits_and_staleness():
    m = sc.robots.iiwa14()
    c = JointAdmittanceHandGuiding(m)
    q = sc.robots.HOME.copy()
    q2, _ = c.step(q, np.full(7, 0.2))
    np.testing.assert_array_equal(q2, q)
    q = m.q_max - 0.01
    c.reset(q)
    for _ in range(3000):
        q, info = c.step(q, np.full(7, 200.0))
        assert np.all(q <= m.q_max) and np.all(np.abs(info.qd) <= m.qd_max)
    _, info = c.step(q, np.ones(7), t=1.0, tau_time=0.5)
    assert info.stale
    with pytest.raises(NonFiniteError, match="tau_ext holds NaN"):
        c.step(q, np.full(7, np.nan))
    with pytest.raises(InputShapeError, match=r"tau_ext must have shape \(7,\)"):
        c.step(q, np.zeros(6))
    with pytest.raises(
        ConfigurationError, match=r"JointAdmittanceConfig\.damping must be a non-empty tuple of values > 0"
    ):
        JointAdmittanceConfig(damping=(0.0,))
    with pytest.raises(ConfigurationError, match=r"JointAdmittanceConfig.speed_margin must be in \(0, 1\]"):
        JointAdmittanceConfig(speed_margin=1.5)
