"""Joint-limit scaling (eqs. 4.22-4.24, Fig. 4.4)."""

import numpy as np
import pytest

from safecobot.control.handguide import joint_limit_factors, joint_limit_scale, scale_joint_velocity
from safecobot.errors import InputValueError

LO, HI, DQ = np.array([-1.0, -1.0]), np.array([1.0, 1.0]), 0.2


def test_factor_follows_the_raised_cosine_towards_a_limit():
    for d in (0.0, 0.05, 0.1, 0.15, 0.2, 0.3):
        a = joint_limit_factors([1.0 - d, -1.0 + d], [1.0, -1.0], LO, HI, DQ)
        expected = 1.0 if d >= DQ else 0.5 * (1 - np.cos(np.pi * d / DQ))
        np.testing.assert_allclose(a, [expected, expected])


def test_moving_away_from_a_limit_is_free():
    np.testing.assert_array_equal(joint_limit_factors([0.99, -0.99], [-1.0, 1.0], LO, HI, DQ), [1.0, 1.0])
    np.testing.assert_array_equal(joint_limit_factors([1.2, 0.0], [1.0, 0.0], LO, HI, DQ), [0.0, 1.0])  # beyond


def test_product_and_velocity_scaling():
    alpha, a = joint_limit_scale([0.9, -0.9], [1.0, -1.0], LO, HI, DQ)
    assert alpha == pytest.approx(a[0] * a[1]) and alpha < 1.0
    qd, al = scale_joint_velocity([1.0, -1.0], [0.9, -0.9], LO, HI, DQ)
    np.testing.assert_allclose(qd, [al, -al])
    with pytest.raises(InputValueError, match="zone must be finite and > 0 rad"):
        joint_limit_factors([0.0], [1.0], [-1.0], [1.0], 0.0)


def test_integrating_the_scaled_velocity_never_crosses_the_limit():
    q, dt = np.array([0.5]), 1e-3
    for _ in range(20000):
        qd, _ = scale_joint_velocity([2.0], q, [-1.0], [1.0], DQ)
        q = q + qd * dt
    assert q[0] < 1.0 and q[0] > 0.95
