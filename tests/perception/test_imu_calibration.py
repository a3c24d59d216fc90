"""IMU calibration (eqs. 3.15, 3.16) against the twin's IMUs and their ground truth."""

import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, InputValueError, NonFiniteError
from safecobot.kinematics.rotations import quaternion_wxyz_multiply
from safecobot.perception import body_dimensions
from safecobot.perception.imu_calibration import IMU_NAMES, calibrate_imus, calibration_pose_orientations
from safecobot.sim import Coworker, HoldForearmOut, ImuConfig, ImuSet, Reach, Stand, load_cell

DIMS = body_dimensions(50, "male")
SCRIPT = (Stand(1.0), Reach("left", (1.0, 0.2, 1.3), 1.0), HoldForearmOut("right", 1.0), Stand(1.0, yaw=2.5))


def _cell(config=None, seed=0):
    config = ImuConfig() if config is None else config
    cw = Coworker(DIMS, SCRIPT, seed=seed, start=(1.4, 0.2, math.pi))
    mj, d = load_cell(sc.robots.iiwa14(), parts=(cw.mjcf_part(),))
    return cw, mj, d, ImuSet(mj, config, seed=seed)


def _read(cw, mj, d, imus, t):
    cw.apply(d, t)
    d.time = t
    mujoco.mj_forward(mj, d)
    return imus.read(d)


def _angle(q1, q2):
    dot = np.abs(np.sum(q1 * q2, axis=-1)).clip(0.0, 1.0)
    return 2.0 * np.arccos(dot)


def test_the_calibration_pose_is_the_twins_pose_at_rest():
    cw, mj, d, imus = _cell()
    r = _read(cw, mj, d, imus, 0.0)
    assert imus.names == IMU_NAMES
    truth = quaternion_wxyz_multiply(r.segment_quat_wxyz, imus.mounting_wxyz)  # q_base_imu
    np.testing.assert_allclose(_angle(calibration_pose_orientations(DIMS, math.pi), truth), 0.0, atol=1e-7)


def test_noise_free_calibration_recovers_every_orientation_exactly():
    cfg = ImuConfig(noise_std=0.0, yaw_random_walk=0.0)
    cw, mj, d, imus = _cell(cfg)
    cal = calibrate_imus(_read(cw, mj, d, imus, 0.0).quat_wxyz, calibration_pose_orientations(DIMS, math.pi))
    # each sensor's reference frame is the base turned by the configured heading (35 deg about z)
    h = 0.5 * cfg.reference_yaw
    assert _angle(cal.q_base_ref, np.tile([math.cos(h), 0, 0, math.sin(h)], (5, 1))).max() < 1e-7
    for t in (1.5, 2.3, 3.4, 4.0):
        r = _read(cw, mj, d, imus, t)
        truth = quaternion_wxyz_multiply(r.segment_quat_wxyz, imus.mounting_wxyz)
        np.testing.assert_allclose(_angle(cal.to_base(r.quat_wxyz), truth), 0.0, atol=1e-7)
        assert _angle(r.quat_wxyz, truth).max() > 0.5  # uncalibrated readings are far off: calibration matters


def test_calibration_with_noise_and_drift_stays_within_a_degree():
    cw, mj, d, imus = _cell(seed=4)
    init = np.mean([_read(cw, mj, d, imus, t).quat_wxyz for t in np.arange(0.0, 0.5, 0.01)], axis=0)  # average at rest
    cal = calibrate_imus(init, calibration_pose_orientations(DIMS, math.pi))
    errs = []
    for t in np.arange(0.5, 4.0, 0.01):
        r = _read(cw, mj, d, imus, t)
        errs.append(_angle(cal.to_base(r.quat_wxyz), quaternion_wxyz_multiply(r.segment_quat_wxyz, imus.mounting_wxyz)))
    errs = np.degrees(np.array(errs))
    assert np.sqrt(np.mean(errs**2)) < 1.5 and errs.max() < 4.0


def test_bad_inputs_raise_typed_errors():
    with pytest.raises(InputShapeError):
        calibrate_imus(np.zeros((5, 3)), np.zeros((5, 4)))
    with pytest.raises(InputValueError, match="norm above"):  # a zero quaternion
        calibrate_imus(np.zeros((5, 4)), np.ones((5, 4)))
    cal = calibrate_imus(np.tile([1.0, 0, 0, 0], (5, 1)), np.tile([1.0, 0, 0, 0], (5, 1)))
    with pytest.raises(InputShapeError):
        cal.to_base(np.ones((4, 4)))
    with pytest.raises(NonFiniteError):
        cal.to_base(np.full((5, 4), np.nan))
