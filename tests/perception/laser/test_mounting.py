"""Scanner pose in the base frame: eq. 3.20 (a translation when parallel) with a heading."""

import math

import numpy as np
import pytest

from safecobot.errors import InputShapeError, NonFiniteError
from safecobot.perception.laser import ScannerMount


def test_parallel_mount_is_the_thesis_translation():
    m = ScannerMount.from_pose((0.3, -0.2, 0.0))
    np.testing.assert_allclose(m.to_base([[1.0, 2.0]]), [[1.3, 1.8]])  # x_b = x_t + (c1, c2)


def test_heading_rotates_and_round_trips(rng):
    m = ScannerMount.from_pose((0.63, 0.63, math.pi / 4))
    np.testing.assert_allclose(m.to_base([1.0, 0.0]), [0.63 + math.sqrt(0.5), 0.63 + math.sqrt(0.5)])
    p = rng.normal(size=(10, 2))
    np.testing.assert_allclose(m.to_scanner(m.to_base(p)), p, atol=1e-12)
    assert ScannerMount.from_pose(m) is m


def test_bad_poses():
    with pytest.raises(InputShapeError):
        ScannerMount.from_pose((1.0, 2.0))
    with pytest.raises(NonFiniteError):
        ScannerMount.from_pose((1.0, np.inf, 0.0))
