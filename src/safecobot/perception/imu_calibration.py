"""IMU calibration into the robot base frame (thesis sec. 3.2.2.1-2, eqs. 3.15 and 3.16).

Each IMU reports its orientation ``w_imu^ref`` (quaternion (w, x, y, z) that turns IMU-frame
vectors into its own reference frame: magnetic north / gravity, or wherever a 6-axis filter
started). The controller needs ``w_imu^b``, the IMU in the robot base frame. Calibration: the
coworker holds a predefined pose, so each IMU's orientation in the base ``w_imu,init^b`` is
known; one reading ``w_imu,init^ref`` in that pose gives the base in the reference frame

    w_b^ref = w_imu,init^ref (w_imu,init^b)^-1                 (eq. 3.15; the thesis writes the
                                                               second factor as w_b^imu,init)

and every later reading maps into the base frame by ``w_imu^b = w_ref^b w_imu^ref`` with
``w_ref^b = (w_b^ref)^-1`` (eq. 3.16). Each IMU has its own reference (their headings differ by
a few degrees in practice), so there is one ``w_ref^b`` per sensor.

:func:`calibration_pose_orientations` gives the IMU orientations of the standard calibration
pose (standing upright facing a known heading, arms hanging) from the body model and the
mountings of sec. 3.2.2; a real cell marks that spot and heading on the floor.

Quaternions are unit, (w, x, y, z), and returned with w >= 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import types

from .._kernel_call import MAT, OUT2, PACKED, Kernel
from ..errors import InputShapeError
from ..kinematics.rotations import (
    canonical_quaternion_wxyz,
    quaternion_wxyz_conjugate,
    quaternion_wxyz_from_matrix,
    quaternion_wxyz_multiply,
    unit_quaternion_wxyz,
)
from . import _imu_kernels as _k
from .anthropometry import BodyDimensions
from .human_capsules import human_capsules_from_angles

# q_base_ref (m, 4), readings (k, 4), reference rows (k,), output rows (k,), out (p, 4)
INT_ROWS = types.Array(types.int64, 1, "A", readonly=True)
_TO_BASE = Kernel(_k.imus_to_base, PACKED, MAT, INT_ROWS, INT_ROWS, OUT2)
_ALL = np.arange(64)
_ALL.setflags(write=False)

_S = np.sqrt(0.5)
#: IMU mountings in their segment frames (thesis sec. 3.2.2), (w, x, y, z). Chest: x down, y left,
#: z out of the chest (segment frame [heading, left, up] -> RotY(+90 deg)). Arms: x along the
#: segment (segment z) -> RotY(-90 deg). The same conventions as the twin's IMUs.
CHEST_MOUNTING_WXYZ = np.array([_S, 0.0, _S, 0.0])
LIMB_MOUNTING_WXYZ = np.array([_S, 0.0, -_S, 0.0])
#: The five IMUs in thesis order, with the capsule index (``CAPSULE_NAMES``) of their segment.
IMU_NAMES = ("chest", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right")
IMU_SEGMENTS = (0, 1, 2, 3, 4)


@dataclass(frozen=True)
class ImuCalibration:
    """Result of eq. 3.15: one ``w_ref^b`` per IMU.

    Attributes
    ----------
    q_base_ref : ndarray, shape (k, 4)
        ``w_ref^b``: each IMU's reference frame in the robot base frame, (w, x, y, z).
    """

    q_base_ref: np.ndarray

    def to_base(self, q_ref_imu, sensors=None) -> np.ndarray:
        """Eq. 3.16: IMU orientations (k, 4) in their reference frames -> in the robot base frame (k, 4).

        ``sensors``: indices (k,) of the calibrated IMUs the rows belong to (default: all, in order).
        """
        ref = self.q_base_ref
        rows = _ALL[: ref.shape[0]] if sensors is None else np.asarray(sensors).reshape(-1)
        q = np.asarray(q_ref_imu)
        out = np.empty((rows.shape[0], 4))
        compiled = (
            rows.dtype == np.int64
            and q.dtype == np.float64
            and q.shape == out.shape
            and ref.dtype == np.float64
            and ref.ndim == 2
            and ref.shape[1] == 4
            and ref.flags.c_contiguous
        )
        if compiled and not _TO_BASE.entry(ref, np.ascontiguousarray(q), rows, _ALL[: rows.shape[0]], out):
            return out
        # anything else (other types, a bad reading or index): the checked path, which names the error
        sel = self.q_base_ref[np.asarray(sensors, dtype=int)] if sensors is not None else self.q_base_ref
        q = unit_quaternion_wxyz(q_ref_imu, "q_ref_imu", sel.shape)
        return canonical_quaternion_wxyz(quaternion_wxyz_multiply(sel, q))


def calibrate_imus(q_ref_imu_init, q_base_imu_init) -> ImuCalibration:
    """Eq. 3.15 for k IMUs: readings (k, 4) taken in the calibration pose, whose base-frame
    orientations (k, 4) are known -> :class:`ImuCalibration`.

    ``w_b^ref = w_imu,init^ref (w_imu,init^b)^-1`` and ``w_ref^b = (w_b^ref)^-1``.
    """
    shape = np.shape(q_ref_imu_init)
    if len(shape) != 2 or shape[1] != 4:
        raise InputShapeError(f"q_ref_imu_init must have shape (k, 4), got {shape}")
    meas = unit_quaternion_wxyz(q_ref_imu_init, "q_ref_imu_init", shape)
    known = unit_quaternion_wxyz(q_base_imu_init, "q_base_imu_init", meas.shape)
    q_ref_base = quaternion_wxyz_multiply(meas, quaternion_wxyz_conjugate(known))
    q = canonical_quaternion_wxyz(quaternion_wxyz_conjugate(q_ref_base))
    q.setflags(write=False)
    return ImuCalibration(q)


def calibration_pose_orientations(dims: BodyDimensions, yaw: float, mountings=None) -> np.ndarray:
    """Base-frame orientations (5, 4) of the five IMUs when the coworker stands upright facing ``yaw``
    [rad] (heading in the robot base frame) with the arms hanging straight down.

    ``mountings`` (5, 4): each IMU in its segment frame (default: the thesis mountings,
    :data:`CHEST_MOUNTING_WXYZ` and :data:`LIMB_MOUNTING_WXYZ`).
    """
    if mountings is None:
        mountings = np.array([CHEST_MOUNTING_WXYZ] + [LIMB_MOUNTING_WXYZ] * 4)
    mount = unit_quaternion_wxyz(mountings, "mountings", (5, 4))
    frames = human_capsules_from_angles(dims, (0.0, 0.0), yaw, np.zeros((2, 4))).frames
    assert frames is not None  # the model from angles always has its segment frames
    seg = np.array([quaternion_wxyz_from_matrix(frames[c]) for c in IMU_SEGMENTS])
    return canonical_quaternion_wxyz(quaternion_wxyz_multiply(seg, mount))


__all__ = [
    "ImuCalibration",
    "calibrate_imus",
    "calibration_pose_orientations",
    "CHEST_MOUNTING_WXYZ",
    "LIMB_MOUNTING_WXYZ",
    "IMU_NAMES",
    "IMU_SEGMENTS",
]
