"""The compiled IMU limb model against its numpy statement (eqs. 3.16-3.22), to the last bit.

The oracle is the model written with the package's numpy quaternion helpers (normalise, Hamilton
product, rotation); the kernels must reproduce it exactly, on random quaternions of any norm and
sign, and refuse non-finite or zero readings without writing anything.
"""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.errors import InputValueError, NonFiniteError
from safecobot.kinematics.rotations import (
    canonical_quaternion_wxyz,
    quaternion_wxyz_multiply,
    rotate_by_quaternion_wxyz,
    unit_quaternion_wxyz,
)
from safecobot.perception import _imu_kernels as K
from safecobot.perception import body_dimensions
from safecobot.perception.fusion import FusionConfig, HumanPoseEstimator
from safecobot.perception.imu_calibration import ImuCalibration, calibrate_imus
from safecobot.perception.imu_limbs import limb_points, pack_upper_body, upper_body_capsules

DIMS = body_dimensions(50, "female")


def numpy_limb_points(dims, p0, q_base):
    """Eqs. 3.17-3.22 with the numpy helpers (the statement the kernels follow)."""
    q = unit_quaternion_wxyz(q_base, "q", (5, 4))
    out = np.empty((2, 4, 3))
    for side, s in ((0, 1.0), (1, -1.0)):
        out[side, 0] = p0
        out[side, 1] = p0 + rotate_by_quaternion_wxyz(q[0], (-dims.d1, s * dims.d2, 0.0))
        out[side, 2] = out[side, 1] + rotate_by_quaternion_wxyz(q[1 + 2 * side], (dims.d3, 0.0, 0.0))
        out[side, 3] = out[side, 2] + rotate_by_quaternion_wxyz(q[2 + 2 * side], (dims.d4, 0.0, 0.0))
    return out


def random_quaternions(rng, k):
    return rng.normal(size=(k, 4)) * rng.uniform(0.5, 2.0, (k, 1))  # any norm, either sign


@pytest.mark.parametrize("seed", range(4))
def test_limb_points_and_capsules_equal_the_numpy_statement(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        q = random_quaternions(rng, 5)
        p0 = rng.uniform(-2, 2, 3)
        np.testing.assert_array_equal(limb_points(DIMS, p0, q), numpy_limb_points(DIMS, p0, q))
        xy, fz = rng.uniform(-2, 2, 2), float(rng.uniform(-1.2, 0.0))
        caps = upper_body_capsules(DIMS, xy, fz, q)
        pts = numpy_limb_points(DIMS, np.array([xy[0], xy[1], fz + DIMS.chest_height]), q)
        np.testing.assert_array_equal(caps.start[1:], [pts[0, 1], pts[0, 2], pts[1, 1], pts[1, 2]])
        np.testing.assert_array_equal(caps.end[1:], [pts[0, 2], pts[0, 3], pts[1, 2], pts[1, 3]])
        assert caps.start[0, 2] == fz + DIMS.trochanterion_height + DIMS.torso_radius
        assert caps.end[0, 2] == fz + DIMS.stature - DIMS.torso_radius


def test_to_base_equals_the_numpy_statement_and_picks_rows():
    rng = np.random.default_rng(7)
    cal = calibrate_imus(random_quaternions(rng, 5), random_quaternions(rng, 5))
    for _ in range(50):
        q = random_quaternions(rng, 5)
        want = canonical_quaternion_wxyz(quaternion_wxyz_multiply(cal.q_base_ref, unit_quaternion_wxyz(q, "q", (5, 4))))
        np.testing.assert_array_equal(cal.to_base(q), want)
        np.testing.assert_array_equal(cal.to_base(q[[3, 1]], [3, 1]), want[[3, 1]])
        np.testing.assert_array_equal(cal.to_base(q.tolist()), want)  # lists take the checked path


def test_bad_readings_are_refused_before_anything_is_written():
    rng = np.random.default_rng(1)
    ref = canonical_quaternion_wxyz(random_quaternions(rng, 5))
    out = np.full((5, 4), 7.0)
    rows = np.arange(5)
    for bad, status in ((np.nan, K.NONFINITE), (0.0, K.BAD_NORM)):
        q = random_quaternions(rng, 5)
        q[3] = bad
        assert K.imus_to_base(ref, q, rows, rows, out) == status
        assert (out == 7.0).all()
    cal = ImuCalibration(ref)
    q = random_quaternions(rng, 5)
    q[2] = 0.0
    with pytest.raises(InputValueError, match="unit quaternion"):
        cal.to_base(q)
    q[2] = np.inf
    with pytest.raises(NonFiniteError):
        upper_body_capsules(DIMS, (0.0, 0.0), -1.0, q)


def test_estimator_offset_velocity_is_the_low_pass_of_the_offset_rate():
    """update_imus: the arm points' rate relative to the torso, low-passed with gain dt / (tau + dt)."""
    rng = np.random.default_rng(3)
    cal = ImuCalibration(canonical_quaternion_wxyz(random_quaternions(rng, 5)))
    cfg = FusionConfig(floor_z=-1.0, velocity_time_constant_s=0.05)
    est = HumanPoseEstimator(DIMS, cal, cfg)
    est._torso = np.zeros(2)  # as after a laser result
    ub = pack_upper_body(DIMS)
    value = np.zeros((2, 5, 3))
    last = None
    for k in range(30):
        t = 0.01 * (k + 1)
        q = random_quaternions(rng, 5)
        est.update_imus(t, q)
        caps = upper_body_capsules(DIMS, (0.0, 0.0), -1.0, cal.to_base(q))
        off = np.stack([caps.start, caps.end])
        if last is not None:
            dt = t - last[0]
            value += (dt / (0.05 + dt)) * ((off - last[1]) / dt - value)
        last = (t, off)
        np.testing.assert_array_equal(est._v_offset, value)
    assert ub.shape == (K.UB_LEN,) and np.abs(value).max() > 0.1
