"""The coworker's upper-body capsules from the laser torso position and five calibrated IMUs
(thesis sec. 3.2.2.3, eqs. 3.17-3.22), in the robot base frame.

For each side (the thesis gives the left; the right mirrors it):

- ``v1 = w_chest (-d1, +-d2, 0) w_chest^-1``: chest point -> shoulder, from the chest IMU
  (x down, y left, z out of the chest);
- ``v2 = w_upper (d3, 0, 0) w_upper^-1``: shoulder -> elbow (upper-arm IMU x along the arm);
- ``v3 = w_fore (d4, 0, 0) w_fore^-1``: elbow -> wrist                              (eq. 3.17)
- ``p0 = (x_t^b, l)``: chest point above the laser torso position, l its height above the
  base's xy plane (eq. 3.19, x_t^b from eq. 3.20); ``p1 = p0 + v1`` (3.18), ``p2 = p1 + v2``
  (3.21), ``p3 = p2 + v3`` (3.22).

The five capsules are the upright torso (hip to stature, as in
:mod:`~safecobot.perception.human_capsules`) and the four arm segments p1 -> p2, p2 -> p3, with
radii from the body's dimensions (:class:`~safecobot.perception.BodyDimensions`: any
percentile, sex or a measured coworker).
"""

from __future__ import annotations

import numpy as np

from .._checks import finite_array, finite_scalar
from ..errors import InputTypeError
from ..kinematics.rotations import rotate_by_quaternion_wxyz, unit_quaternion_wxyz
from .anthropometry import BodyDimensions
from .human_capsules import CAPSULE_NAMES, HumanCapsules, capsule_radii

#: Names of the five upper-body capsules, in output order.
UPPER_BODY = CAPSULE_NAMES[:5]


def limb_points(dims: BodyDimensions, chest_point, q_base_imu) -> np.ndarray:
    """Chest, shoulder, elbow and wrist points per side (eqs. 3.17-3.22), robot base frame [m].

    Parameters
    ----------
    dims : BodyDimensions
    chest_point : array_like, shape (3,)
        ``p0``: the chest point in the base frame [m] (eq. 3.19).
    q_base_imu : array_like, shape (5, 4)
        IMU orientations in the base frame (eq. 3.16), (w, x, y, z), order chest, upper arm
        left, forearm left, upper arm right, forearm right.

    Returns
    -------
    ndarray, shape (2, 4, 3)
        ``[side, k]``: side 0 left, 1 right; k = 0 chest point p0, 1 shoulder p1, 2 elbow p2,
        3 wrist p3.
    """
    if not isinstance(dims, BodyDimensions):
        raise InputTypeError(f"dims must be a BodyDimensions, got {type(dims).__name__}")
    p0 = finite_array(chest_point, (3,), "chest_point")
    q = unit_quaternion_wxyz(q_base_imu, "q_base_imu", (5, 4))
    out = np.empty((2, 4, 3))
    for side, s in ((0, 1.0), (1, -1.0)):
        upper, fore = q[1 + 2 * side], q[2 + 2 * side]
        out[side, 0] = p0
        out[side, 1] = p0 + rotate_by_quaternion_wxyz(q[0], (-dims.d1, s * dims.d2, 0.0))  # eqs. 3.17, 3.18
        out[side, 2] = out[side, 1] + rotate_by_quaternion_wxyz(upper, (dims.d3, 0.0, 0.0))  # eq. 3.21
        out[side, 3] = out[side, 2] + rotate_by_quaternion_wxyz(fore, (dims.d4, 0.0, 0.0))  # eq. 3.22
    return out


def upper_body_capsules(dims: BodyDimensions, torso_xy, floor_z: float, q_base_imu) -> HumanCapsules:
    """The five upper-body capsules in the robot base frame from the laser torso position and the IMUs.

    Parameters
    ----------
    dims : BodyDimensions
    torso_xy : array_like, shape (2,)
        Torso axis position in the base frame [m] (laser: eqs. 3.13, 3.14, 3.20).
    floor_z : float
        Height of the floor in the base frame [m] (negative for a robot on a table: -1.0 in the
        thesis cell), so that the chest point is at ``l = floor_z + chest_height``.
    q_base_imu : array_like, shape (5, 4)
        See :func:`limb_points`.

    Returns
    -------
    HumanCapsules
        Names :data:`UPPER_BODY`; ``start``/``end`` (5, 3): torso bottom -> top, then shoulder ->
        elbow and elbow -> wrist per side; ``frames`` None.
    """
    xy = finite_array(torso_xy, (2,), "torso_xy")
    fz = finite_scalar(floor_z, "floor_z")
    pts = limb_points(dims, (xy[0], xy[1], fz + dims.chest_height), q_base_imu)
    start, end = np.empty((5, 3)), np.empty((5, 3))
    start[0] = (xy[0], xy[1], fz + dims.trochanterion_height + dims.torso_radius)
    end[0] = (xy[0], xy[1], fz + dims.stature - dims.torso_radius)
    for side in range(2):
        start[1 + 2 * side], end[1 + 2 * side] = pts[side, 1], pts[side, 2]
        start[2 + 2 * side], end[2 + 2 * side] = pts[side, 2], pts[side, 3]
    return HumanCapsules(UPPER_BODY, start, end, capsule_radii(dims)[:5])


def heading_from_chest(q_base_chest) -> float:
    """Heading [rad] of the coworker in the base frame: the chest IMU's z axis (out of the chest)
    projected on the floor."""
    z = rotate_by_quaternion_wxyz(unit_quaternion_wxyz(q_base_chest, "q_base_chest"), (0.0, 0.0, 1.0))
    return float(np.arctan2(z[1], z[0]))


__all__ = ["limb_points", "upper_body_capsules", "heading_from_chest", "UPPER_BODY"]
