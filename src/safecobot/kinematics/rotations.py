"""Rotation helpers: rotation vectors and quaternions (w, x, y, z)."""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite_array
from ..errors import InputValueError


def canonical_quaternion_wxyz(q) -> np.ndarray:
    """``q / |q|`` in the w >= 0 hemisphere, for one (4,) or many (..., 4) quaternions (w, x, y, z).

    The one normalise-and-sign operation of the package; no validation (see
    :func:`unit_quaternion_wxyz` for checked input). A zero quaternion gives NaN.
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return q * np.where(q[..., :1] < 0.0, -1.0, 1.0)


def unit_quaternion_wxyz(
    q, name: str = "quaternion", shape: tuple[int, ...] = (4,), norm_range: tuple[float, float] = (1e-9, math.inf)
) -> np.ndarray:
    """Validated unit quaternions (w, x, y, z) of ``shape`` (..., 4): normalised, w >= 0.

    Raises
    ------
    InputShapeError, InputTypeError, NonFiniteError
        Wrong shape, not numeric, NaN or infinite.
    InputValueError
        A norm outside ``norm_range`` (a zero quaternion, or one too far from unit to be one).
    """
    arr = finite_array(q, shape, name)
    n = np.linalg.norm(arr, axis=-1)
    lo, hi = norm_range
    if np.any(n <= lo) or np.any(n >= hi):
        bad = float(np.ravel(n)[np.flatnonzero((np.ravel(n) <= lo) | (np.ravel(n) >= hi))[0]])
        want = f"a norm above {lo:g}" if math.isinf(hi) else f"a norm in ({lo:g}, {hi:g})"
        raise InputValueError(
            f"{name} must be (close to) a unit quaternion (w, x, y, z) with {want}, got norm {bad:.6g}"
        )
    return canonical_quaternion_wxyz(arr)


def quaternion_wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix (3, 3) (Shepperd's method)."""
    t = np.trace(R)
    m = np.array([t, R[0, 0], R[1, 1], R[2, 2]])
    i = int(np.argmax(m))
    if i == 0:
        w = 0.5 * np.sqrt(1.0 + t)
        x, y, z = (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    elif i == 1:
        x = 0.5 * np.sqrt(max(1.0 + 2 * R[0, 0] - t, 0.0))
        w, y, z = (R[2, 1] - R[1, 2]) / (4 * x), (R[0, 1] + R[1, 0]) / (4 * x), (R[0, 2] + R[2, 0]) / (4 * x)
    elif i == 2:
        y = 0.5 * np.sqrt(max(1.0 + 2 * R[1, 1] - t, 0.0))
        w, x, z = (R[0, 2] - R[2, 0]) / (4 * y), (R[0, 1] + R[1, 0]) / (4 * y), (R[1, 2] + R[2, 1]) / (4 * y)
    else:
        z = 0.5 * np.sqrt(max(1.0 + 2 * R[2, 2] - t, 0.0))
        w, x, y = (R[1, 0] - R[0, 1]) / (4 * z), (R[0, 2] + R[2, 0]) / (4 * z), (R[1, 2] + R[2, 1]) / (4 * z)
    return canonical_quaternion_wxyz(np.array([w, x, y, z]))


def matrix_from_quaternion_wxyz(qwxyz) -> np.ndarray:
    """Rotation matrix (3, 3) of a quaternion (w, x, y, z); the quaternion is normalised first."""
    w, x, y, z = np.asarray(qwxyz, dtype=float) / np.linalg.norm(qwxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (3,) [rad] of a rotation matrix, exact up to and including pi."""
    w, x, y, z = quaternion_wxyz_from_matrix(R)
    s = np.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return 2.0 * np.array([x, y, z])  # first order: angle ~ 2 s
    return (2.0 * np.arctan2(s, w) / s) * np.array([x, y, z])


def pose_error(T_target: np.ndarray, T: np.ndarray) -> np.ndarray:
    """6-vector [position error; rotation-vector error] in the base frame that moves T to T_target."""
    e = np.empty(6)
    e[:3] = T_target[:3, 3] - T[:3, 3]
    e[3:] = rotation_vector(T_target[:3, :3] @ T[:3, :3].T)
    return e


def quaternion_wxyz_multiply(a, b) -> np.ndarray:
    """Hamilton product ``a * b`` of quaternions (w, x, y, z), broadcast over leading axes (..., 4).

    With active rotations ``q_a_c = q_a_b * q_b_c`` (frame c expressed in frame a).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quaternion_wxyz_conjugate(q) -> np.ndarray:
    """Conjugate (w, -x, -y, -z) (..., 4): the inverse rotation of a unit quaternion."""
    q = np.array(q, dtype=float)
    q[..., 1:] *= -1.0
    return q


def rotate_by_quaternion_wxyz(q, v) -> np.ndarray:
    """``q v q^-1`` for unit quaternions q (..., 4) and vectors v (..., 3), broadcast (thesis eq. 3.17)."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)
