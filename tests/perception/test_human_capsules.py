"""Capsule model of the coworker (thesis eqs. 3.17-3.22) against hand-computed geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import InputShapeError, InputTypeError, JointLimitError, NonFiniteError
from safecobot.kinematics.rotations import quaternion_wxyz_from_matrix
from safecobot.perception import (
    ARM_ANGLE_RANGES,
    CAPSULE_NAMES,
    arm_directions,
    arm_directions_from_imus,
    body_dimensions,
    human_capsules,
    human_capsules_from_angles,
)

D = body_dimensions()
ZERO = np.zeros((2, 4))


def _lengths(c):
    return np.linalg.norm(c.end - c.start, axis=1)


@pytest.mark.parametrize(
    "dims", [body_dimensions(5, "female"), D, body_dimensions(95, "male")], ids=["f5", "m50", "m95"]
)
def test_lengths_and_radii_match_dimensions(dims):
    c = human_capsules_from_angles(dims, (0.3, -0.2), 0.4, [[0.5, 0.2, 1.0, 0.3], [1.0, 0.0, 0.2, 0.0]], (0.2, -0.2))
    assert c.names == CAPSULE_NAMES
    L = _lengths(c)
    r = dims.torso_radius
    np.testing.assert_allclose(
        L,
        [
            dims.stature - dims.trochanterion_height - 2 * r,
            dims.d3,
            dims.d4,
            dims.d3,
            dims.d4,
            dims.tibial_height - dims.lateral_malleolus_height,
            dims.tibial_height - dims.lateral_malleolus_height,
        ],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        c.radius,
        [
            r,
            dims.upper_arm_radius,
            dims.forearm_radius,
            dims.upper_arm_radius,
            dims.forearm_radius,
            dims.calf_radius,
            dims.calf_radius,
        ],
    )
    # torso covers the head and the chest depth
    assert r >= dims.head_radius and r >= dims.chest_depth / 2


def test_standing_pose_points_by_hand():
    # facing +y: left is -x
    c = human_capsules_from_angles(D, (1.0, 2.0), np.pi / 2, ZERO)
    np.testing.assert_allclose(c.start[0], [1.0, 2.0, 0.899 + 0.145], atol=1e-12)
    np.testing.assert_allclose(c.end[0], [1.0, 2.0, 1.755 - 0.145], atol=1e-12)
    sh_l = [1.0 - 0.2075, 2.0, 1.439]  # eq. 3.18: chest point + v1, v1 = (-d1, d2, 0) in the chest IMU
    np.testing.assert_allclose(c.start[1], sh_l, atol=1e-12)
    np.testing.assert_allclose(c.end[1], [1.0 - 0.2075, 2.0, 1.439 - 0.335], atol=1e-12)  # eq. 3.21
    np.testing.assert_allclose(c.end[2], [1.0 - 0.2075, 2.0, 1.439 - 0.602], atol=1e-12)  # eq. 3.22
    np.testing.assert_allclose(c.start[3], [1.0 + 0.2075, 2.0, 1.439], atol=1e-12)
    np.testing.assert_allclose(c.start[5], [1.0 - 0.11, 2.0, 0.073], atol=1e-12)
    np.testing.assert_allclose(c.end[6], [1.0 + 0.11, 2.0, 0.468], atol=1e-12)


def test_legs_at_scanner_height_and_plausible_stance():
    c = human_capsules_from_angles(D, (0.0, 0.0), 0.0, ZERO)
    lo = c.start[5:, 2] - c.radius[5:]
    hi = c.end[5:, 2] + c.radius[5:]
    assert np.all(lo < 0.05) and np.all(hi > 0.45)  # covers scanner planes from ~5 to 45 cm
    gap = np.linalg.norm(c.start[5] - c.start[6]) - 2 * D.calf_radius
    assert 0.18 < np.linalg.norm(c.start[5] - c.start[6]) < 0.30
    assert gap > 0.06  # separable by leg_detector's 0.06 m connection threshold
    # the torso is the midpoint of the legs at every height (eq. 3.14), swinging or not
    c = human_capsules_from_angles(D, (0.5, 0.5), 0.3, ZERO, (0.3, -0.3))
    np.testing.assert_allclose(0.5 * (c.start[5, :2] + c.start[6, :2]), [0.5, 0.5], atol=1e-12)
    assert np.linalg.norm(c.start[5, :2] - c.start[6, :2]) > 0.4


def test_forearm_held_out_points_forward():
    a = np.array([[0.0, 0.0, np.pi / 2, 0.0], [0.0, 0.0, 0.0, 0.0]])
    d = arm_directions(0.0, a)
    np.testing.assert_allclose(d[0, 0], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(d[0, 1], [1, 0, 0], atol=1e-12)
    a[0, 3] = -np.pi / 2  # humeral rotation turns the horizontal forearm: -90 deg -> to the left
    np.testing.assert_allclose(arm_directions(0.0, a)[0, 1], [0, 1, 0], atol=1e-12)
    # abduction is outwards for both sides
    a = np.array([[0.0, np.pi / 2, 0.0, 0.0], [0.0, np.pi / 2, 0.0, 0.0]])
    d = arm_directions(0.0, a)
    np.testing.assert_allclose(d[:, 0], [[0, 1, 0], [0, -1, 0]], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(-np.pi, np.pi), st.lists(st.floats(0, 1), min_size=8, max_size=8))
def test_angles_and_directions_agree_and_frames_are_rotations(yaw, u):
    lo, hi = ARM_ANGLE_RANGES[:, 0], ARM_ANGLE_RANGES[:, 1]
    a = lo + (hi - lo) * np.reshape(u, (2, 4))
    c1 = human_capsules_from_angles(D, (0.1, 0.2), yaw, a)
    c2 = human_capsules(D, (0.1, 0.2), yaw, arm_directions(yaw, a))
    np.testing.assert_allclose(c1.end, c2.end, atol=1e-12)
    F = c1.frames
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", F, F), np.broadcast_to(np.eye(3), F.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(F), 1.0, atol=1e-12)
    axis = (c1.end - c1.start) / _lengths(c1)[:, None]
    np.testing.assert_allclose(F[:, :, 2], axis, atol=1e-12)
    # IMU path (eq. 3.17): an IMU with x along the segment gives back the same directions
    q = np.empty((2, 2, 4))
    for k in range(2):
        for s in range(2):
            R = F[1 + 2 * k + s]
            q[k, s] = quaternion_wxyz_from_matrix(R[:, [2, 0, 1]])  # IMU x = segment z
    np.testing.assert_allclose(arm_directions_from_imus(q), arm_directions(yaw, a), atol=1e-12)


def test_bad_inputs_raise_typed_errors():
    dirs = arm_directions(0.0, ZERO)
    with pytest.raises(InputShapeError):
        human_capsules(D, (0.0, 0.0, 0.0), 0.0, dirs)
    with pytest.raises(InputShapeError):
        human_capsules(D, (0.0, 0.0), 0.0, dirs[0])
    with pytest.raises(NonFiniteError):
        human_capsules(D, (np.nan, 0.0), 0.0, dirs)
    with pytest.raises(NonFiniteError):
        human_capsules(D, (0.0, 0.0), np.inf, dirs)
    with pytest.raises(NonFiniteError, match="zero vector"):
        human_capsules(D, (0.0, 0.0), 0.0, np.zeros((2, 2, 3)))
    with pytest.raises(JointLimitError, match="left arm elbow"):
        human_capsules_from_angles(D, (0.0, 0.0), 0.0, [[0, 0, 3.0, 0], [0, 0, 0, 0]])
    with pytest.raises(JointLimitError):
        human_capsules(D, (0.0, 0.0), 0.0, dirs, (2.0, 0.0))
    with pytest.raises(InputTypeError, match="dims must be a BodyDimensions, got str"):
        human_capsules("P50", (0.0, 0.0), 0.0, dirs)
    # directions are normalised, not rejected
    c = human_capsules(D, (0.0, 0.0), 0.0, 3.0 * dirs)
    np.testing.assert_allclose(_lengths(c)[1:5], [D.d3, D.d4, D.d3, D.d4])
