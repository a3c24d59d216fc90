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
from .._kernel_call import FLOAT, OUT1, OUT2, OUT3, Kernel
from ..errors import InputTypeError
from ..kinematics.rotations import rotate_by_quaternion_wxyz, unit_quaternion_wxyz
from . import _imu_kernels as _k
from .anthropometry import BodyDimensions
from .human_capsules import CAPSULE_NAMES, HumanCapsules, capsule_radii

#: Names of the five upper-body capsules, in output order.
UPPER_BODY = CAPSULE_NAMES[:5]

# ub, p0 x, y, z, q (5, 4), out (2, 4, 3)
_LIMB_POINTS = Kernel(_k.limb_points_kernel, OUT1, FLOAT, FLOAT, FLOAT, OUT2, OUT3)
# ub, torso x, y, floor z, q (5, 4), points (2, 4, 3), start, end (5, 3)
_UPPER_BODY = Kernel(_k.upper_body_kernel, OUT1, FLOAT, FLOAT, FLOAT, OUT2, OUT3, OUT2, OUT2)


def pack_upper_body(dims: BodyDimensions) -> np.ndarray:
    """The dimensions the limb model uses as one float64 vector (layout ``UB_*`` of the kernels) [m]."""
    if not isinstance(dims, BodyDimensions):
        raise InputTypeError(f"dims must be a BodyDimensions, got {type(dims).__name__}")
    ub = np.empty(_k.UB_LEN)
    ub[_k.UB_CHEST], ub[_k.UB_D1], ub[_k.UB_D2] = dims.chest_height, dims.d1, dims.d2
    ub[_k.UB_D3], ub[_k.UB_D4], ub[_k.UB_HIP] = dims.d3, dims.d4, dims.trochanterion_height
    ub[_k.UB_TORSO_R], ub[_k.UB_STATURE] = dims.torso_radius, dims.stature
    return ub


def _quaternions(q_base_imu) -> np.ndarray:
    """(5, 4) C-contiguous float64 as given (the kernels normalise; they refuse bad rows)."""
    if type(q_base_imu) is np.ndarray and q_base_imu.dtype == np.float64 and q_base_imu.shape == (5, 4):
        return np.ascontiguousarray(q_base_imu)
    return finite_array(q_base_imu, (5, 4), "q_base_imu")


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
    ub = pack_upper_body(dims)
    p0 = finite_array(chest_point, (3,), "chest_point")
    q = _quaternions(q_base_imu)
    out = np.empty((2, 4, 3))
    if _LIMB_POINTS.entry(ub, float(p0[0]), float(p0[1]), float(p0[2]), q, out):
        unit_quaternion_wxyz(q, "q_base_imu", (5, 4))  # raises the typed error naming the bad row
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
    ub = pack_upper_body(dims)
    xy = finite_array(torso_xy, (2,), "torso_xy")
    fz = finite_scalar(floor_z, "floor_z")
    start, end = upper_body_arrays(ub, float(xy[0]), float(xy[1]), fz, _quaternions(q_base_imu))
    return HumanCapsules(UPPER_BODY, start, end, capsule_radii(dims)[:5])


def upper_body_arrays(ub: np.ndarray, x: float, y: float, fz: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Capsule axes ``start``, ``end`` (5, 3) of :func:`upper_body_capsules` from the packed dimensions
    (:func:`pack_upper_body`), finite floats and IMU quaternions (5, 4) C-contiguous float64."""
    start, end, pts = np.empty((5, 3)), np.empty((5, 3)), np.empty((2, 4, 3))
    if _UPPER_BODY.entry(ub, x, y, fz, q, pts, start, end):
        unit_quaternion_wxyz(q, "q_base_imu", (5, 4))  # raises the typed error naming the bad row
    return start, end


def heading_from_chest(q_base_chest) -> float:
    """Heading [rad] of the coworker in the base frame: the chest IMU's z axis (out of the chest)
    projected on the floor."""
    z = rotate_by_quaternion_wxyz(unit_quaternion_wxyz(q_base_chest, "q_base_chest"), (0.0, 0.0, 1.0))
    return float(np.arctan2(z[1], z[0]))


__all__ = [
    "limb_points",
    "upper_body_capsules",
    "upper_body_arrays",
    "pack_upper_body",
    "heading_from_chest",
    "UPPER_BODY",
]
