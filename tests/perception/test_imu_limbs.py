"""Upper-body capsules from the laser torso and calibrated IMUs (eqs. 3.17-3.22) against the twin's coworker."""

import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputShapeError, InputTypeError, NonFiniteError
from safecobot.perception import body_dimensions
from safecobot.perception.imu_calibration import calibrate_imus, calibration_pose_orientations
from safecobot.perception.imu_limbs import UPPER_BODY, heading_from_chest, limb_points, upper_body_capsules
from safecobot.sim import (
    CellLayout,
    Coworker,
    HoldForearmOut,
    ImuConfig,
    ImuSet,
    LowerArm,
    Reach,
    Stand,
    Walk,
    load_cell,
)

LAYOUT = CellLayout()
FLOOR_Z = -LAYOUT.table_height  # the floor in the robot base frame


def _run(dims, config, seed=0):
    """Yield (truth capsules in the base frame, IMU orientations in the base frame) over a scripted motion."""
    script = (
        Stand(1.0),
        Reach("left", (0.95, 0.25, 1.25), 1.0),
        HoldForearmOut("right", 1.0),
        LowerArm("left", 0.5),
        Walk(((1.2, -0.6),), speed=0.8),
        Stand(1.0, yaw=2.0),
    )
    cw = Coworker(dims, script, seed=seed, start=(1.4, 0.2, math.pi))
    mj, d = load_cell(sc.robots.iiwa14(), LAYOUT, parts=(cw.mjcf_part(),))
    imus = ImuSet(mj, config, seed=seed)
    base = LAYOUT.robot_base()

    def read(t):
        cw.apply(d, t)
        d.time = t
        mujoco.mj_forward(mj, d)
        return imus.read(d)

    cal = calibrate_imus(read(0.0).quat_wxyz, calibration_pose_orientations(dims, math.pi))
    for t in np.arange(0.02, cw.duration, 0.02):
        q = cal.to_base(read(t).quat_wxyz)
        s, e, _r = cw.capsules(t)
        yield t, s - base, e - base, q


@pytest.mark.parametrize("percentile,sex", [(50, "male"), (5, "female"), (95, "male")])
def test_noise_free_imus_give_the_true_arm_capsules(percentile, sex):
    dims = body_dimensions(percentile, sex)
    for _t, s, e, q in _run(dims, ImuConfig(noise_std=0.0, yaw_random_walk=0.0)):
        caps = upper_body_capsules(dims, s[0, :2], FLOOR_Z, q)
        np.testing.assert_allclose(caps.start, s[:5], atol=1e-7)
        np.testing.assert_allclose(caps.end, e[:5], atol=1e-7)
        assert caps.names == UPPER_BODY


def test_limb_end_points_within_5_cm_with_noisy_calibrated_imus():
    dims = body_dimensions(50, "male")
    errs = []
    for _t, s, e, q in _run(dims, ImuConfig(), seed=3):
        caps = upper_body_capsules(dims, s[0, :2], FLOOR_Z, q)
        errs.append(np.linalg.norm(caps.end[1:5] - e[1:5], axis=1))  # elbows and wrists
    errs = np.array(errs)
    rms = np.sqrt(np.mean(errs**2))
    assert rms < 0.02 and errs.max() < 0.05, (rms, errs.max())


def test_points_chain_the_segment_lengths_and_the_heading_is_the_chest_normal():
    dims = body_dimensions(50, "female")
    q = calibration_pose_orientations(dims, 0.7)
    pts = limb_points(dims, (0.3, -0.2, 0.4), q)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 2] - pts[:, 1], axis=1), dims.d3, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 3] - pts[:, 2], axis=1), dims.d4, atol=1e-12)
    np.testing.assert_allclose(pts[:, 1, 2], 0.4 + dims.d1, atol=1e-12)  # shoulders d1 above the chest point
    np.testing.assert_allclose(np.linalg.norm(pts[0, 1] - pts[1, 1]), 2 * dims.d2, atol=1e-12)
    np.testing.assert_allclose(pts[:, 3, 2], 0.4 + dims.d1 - dims.d3 - dims.d4, atol=1e-12)  # arms hang
    assert heading_from_chest(q[0]) == pytest.approx(0.7)


def test_bad_inputs_raise_typed_errors():
    dims = body_dimensions()
    q = calibration_pose_orientations(dims, 0.0)
    with pytest.raises(InputShapeError):
        limb_points(dims, (0.0, 0.0), q)
    with pytest.raises(InputTypeError, match="dims must be a BodyDimensions, got str"):
        limb_points("tall", (0.0, 0.0, 1.0), q)
    with pytest.raises(NonFiniteError):
        upper_body_capsules(dims, (np.nan, 0.0), -1.0, q)
    with pytest.raises(InputShapeError):
        upper_body_capsules(dims, (0.0, 0.0), -1.0, q[:4])
