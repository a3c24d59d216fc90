"""Coulomb/viscous mapping (eqs. 4.13-4.17)."""

import numpy as np
import pytest

from safecobot.control.handguide import coulomb_viscous, eef_velocity
from safecobot.errors import InputValueError, NonFiniteError


def test_no_motion_at_or_below_the_threshold():
    np.testing.assert_array_equal(coulomb_viscous([0.0, 8.0, 0.0], 8.1, 120.0), np.zeros(3))
    np.testing.assert_array_equal(coulomb_viscous([0.0, 0.0, 0.0], 0.0, 120.0), np.zeros(3))


def test_speed_is_the_excess_over_the_threshold_along_the_command(rng):
    for _ in range(20):
        f = rng.normal(0, 20, 3)
        v = coulomb_viscous(f, 8.1, 120.0)
        n = np.linalg.norm(f)
        expected = 0.0 if n <= 8.1 else (n - 8.1) / 120.0
        assert np.linalg.norm(v) == pytest.approx(expected, abs=1e-15)
        if expected:
            np.testing.assert_allclose(v / np.linalg.norm(v), f / n)


def test_cap_and_stacking():
    v = coulomb_viscous([100.0, 0.0, 0.0], 8.1, 120.0, cap=0.25)
    np.testing.assert_allclose(v, [0.25, 0.0, 0.0])
    np.testing.assert_array_equal(eef_velocity([1, 2, 3], [4, 5, 6]), [1, 2, 3, 4, 5, 6])
    with pytest.raises(InputValueError, match="gain > 0"):
        coulomb_viscous([1.0, 0, 0], 1.0, 0.0)
    with pytest.raises(NonFiniteError):
        coulomb_viscous([np.inf, 0, 0], 1.0, 1.0)
