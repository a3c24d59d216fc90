"""Rotation helpers: rotation vectors and quaternions (w, x, y, z).

Single quaternions and vectors take a scalar path (Python floats, the same operations in the same
order as the broadcast numpy path, so the results are identical): numpy's per-call overhead made
one rotation cost tens of microseconds, and IK, the KST motions and the IMU limb model call these
in loops.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite_array
from ..errors import InputShapeError, InputValueError


def canonical_quaternion_wxyz(q) -> np.ndarray:
    """``q / |q|`` in the w >= 0 hemisphere, for one (4,) or many (..., 4) quaternions (w, x, y, z).

    The one normalise-and-sign operation of the package; no validation (see
    :func:`unit_quaternion_wxyz` for checked input). A zero quaternion gives NaN.
    """
    q = np.asarray(q, dtype=float)
    if q.shape == (4,):
        return np.array(_canonical(*q.tolist()))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return q * np.where(q[..., :1] < 0.0, -1.0, 1.0)


def _canonical(w: float, x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """:func:`canonical_quaternion_wxyz` of one quaternion, in floats (same rounding as numpy's path)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0 or n != n:
        return math.nan, math.nan, math.nan, math.nan
    w, x, y, z = w / n, x / n, y / n, z / n
    s = -1.0 if w < 0.0 else 1.0
    return w * s, x * s, y * s, z * s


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
    return np.array(_canonical(*_shepperd(R)))


def _shepperd(R) -> tuple[float, float, float, float]:
    """Shepperd's quaternion of a rotation matrix (3, 3), before normalisation, in floats."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise InputShapeError(f"a rotation matrix must have shape (3, 3), got {R.shape}")
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    t = r00 + r11 + r22
    i = max(range(4), key=(t, r00, r11, r22).__getitem__)  # the first largest, as numpy's argmax
    if i == 0:
        w = 0.5 * math.sqrt(1.0 + t)
        x, y, z = (r21 - r12) / (4 * w), (r02 - r20) / (4 * w), (r10 - r01) / (4 * w)
    elif i == 1:
        x = 0.5 * math.sqrt(max(1.0 + 2 * r00 - t, 0.0))
        w, y, z = (r21 - r12) / (4 * x), (r01 + r10) / (4 * x), (r02 + r20) / (4 * x)
    elif i == 2:
        y = 0.5 * math.sqrt(max(1.0 + 2 * r11 - t, 0.0))
        w, x, z = (r02 - r20) / (4 * y), (r01 + r10) / (4 * y), (r12 + r21) / (4 * y)
    else:
        z = 0.5 * math.sqrt(max(1.0 + 2 * r22 - t, 0.0))
        w, x, y = (r10 - r01) / (4 * z), (r02 + r20) / (4 * z), (r12 + r21) / (4 * z)
    return w, x, y, z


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
    w, x, y, z = _canonical(*_shepperd(R))
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return np.array([2.0 * x, 2.0 * y, 2.0 * z])  # first order: angle ~ 2 s
    f = 2.0 * math.atan2(s, w) / s
    return np.array([f * x, f * y, f * z])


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
    if a.shape == b.shape == (4,):
        (aw, ax, ay, az), (bw, bx, by, bz) = a.tolist(), b.tolist()
        return np.array(
            [
                aw * bw - ax * bx - ay * by - az * bz,
                aw * bx + ax * bw + ay * bz - az * by,
                aw * by - ax * bz + ay * bw + az * bx,
                aw * bz + ax * by - ay * bx + az * bw,
            ]
        )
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
    if q.shape == (4,) and v.shape == (3,):
        (w, ux, uy, uz), (vx, vy, vz) = q.tolist(), v.tolist()
        tx, ty, tz = 2.0 * (uy * vz - uz * vy), 2.0 * (uz * vx - ux * vz), 2.0 * (ux * vy - uy * vx)
        return np.array(
            [
                vx + w * tx + (uy * tz - uz * ty),
                vy + w * ty + (uz * tx - ux * tz),
                vz + w * tz + (ux * ty - uy * tx),
            ]
        )
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)
