"""Numba kernels of the IMU limb model (thesis eqs. 3.16-3.22): calibrated IMUs to arm points.

The public functions (``ImuCalibration.to_base``, ``limb_points``, ``upper_body_capsules``,
``HumanPoseEstimator``) validate their inputs and call these; a kernel that finds a bad input
returns a non-zero status before writing anything, and the caller then raises the typed error
through its checked path. The arithmetic is the numpy statement's, operation for operation
(normalise then flip to w >= 0; the Hamilton product; ``v + w t + u x t`` for a rotation), so the
results equal the plain-numpy ones.

Quaternions are rows (w, x, y, z). The upper-body vector ``ub`` (:data:`UB_LEN`) holds, in
metres: chest height, d1, d2, d3, d4, trochanterion height, torso radius, stature.
"""

from __future__ import annotations

import math

from numba import njit

from .._kernel_call import NONFINITE, OK, SHAPE

#: Layout of the upper-body vector (``pack_upper_body`` in imu_limbs.py).
UB_CHEST, UB_D1, UB_D2, UB_D3, UB_D4, UB_HIP, UB_TORSO_R, UB_STATURE = range(8)
UB_LEN = 8
#: A quaternion norm at or below this is no rotation (``unit_quaternion_wxyz``'s lower bound).
MIN_NORM = 1e-9
#: Status of a quaternion whose norm is too small (not a code of safecobot._kernel_call: the
#: callers re-check through their validated path, which names the error).
BAD_NORM = 100


@njit(cache=True, inline="always")
def _row_status(q, i):
    w, x, y, z = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
    if not (math.isfinite(w) and math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        return NONFINITE
    if not math.sqrt(w * w + x * x + y * y + z * z) > MIN_NORM:
        return BAD_NORM
    return OK


@njit(cache=True, inline="always")
def _canonical(w, x, y, z):
    """``q / |q|`` with w >= 0 (the package's one normalise-and-sign operation)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    if w < 0.0:
        return -w, -x, -y, -z
    return w, x, y, z


@njit(cache=True, inline="always")
def _rotate(w, ux, uy, uz, vx, vy, vz):
    """``q v q^-1`` for a unit quaternion (w, u) (eq. 3.17): ``v + w t + u x t``, ``t = 2 u x v``."""
    tx, ty, tz = 2.0 * (uy * vz - uz * vy), 2.0 * (uz * vx - ux * vz), 2.0 * (ux * vy - uy * vx)
    return (
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    )


@njit(cache=True)
def imus_to_base(q_base_ref, q_ref_imu, ref_rows, out_rows, q_out):
    """Eq. 3.16 for k IMUs: ``q_out[out_rows[i]] = canonical(q_base_ref[ref_rows[i]] * canonical(q_ref_imu[i]))``.

    ``q_base_ref`` (m, 4), ``q_ref_imu`` (k, 4), ``ref_rows`` and ``out_rows`` (k,) row indices,
    ``q_out`` (p, 4). Returns a status; nothing is written unless every reading is finite with a
    norm above :data:`MIN_NORM` and every index is in range (then OK).
    """
    k = q_ref_imu.shape[0]
    if ref_rows.shape[0] != k or out_rows.shape[0] != k or q_ref_imu.shape[1] != 4:
        return SHAPE
    for i in range(k):
        s = _row_status(q_ref_imu, i)
        if s != OK:
            return s
        if not (0 <= ref_rows[i] < q_base_ref.shape[0] and 0 <= out_rows[i] < q_out.shape[0]):
            return SHAPE
    for i in range(k):
        j = ref_rows[i]
        bw, bx, by, bz = _canonical(q_ref_imu[i, 0], q_ref_imu[i, 1], q_ref_imu[i, 2], q_ref_imu[i, 3])
        aw, ax, ay, az = q_base_ref[j, 0], q_base_ref[j, 1], q_base_ref[j, 2], q_base_ref[j, 3]
        w, x, y, z = _canonical(
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        )
        o = out_rows[i]
        q_out[o, 0], q_out[o, 1], q_out[o, 2], q_out[o, 3] = w, x, y, z
    return OK


@njit(cache=True, inline="always")
def _limb_points(ub, p0x, p0y, p0z, q, out):
    """Eqs. 3.17-3.22 into ``out`` (2, 4, 3) from unit quaternions ``q`` (5, 4) (already checked)."""
    cw, cx, cy, cz = _canonical(q[0, 0], q[0, 1], q[0, 2], q[0, 3])
    for side in range(2):
        s = 1.0 if side == 0 else -1.0
        out[side, 0, 0], out[side, 0, 1], out[side, 0, 2] = p0x, p0y, p0z
        rx, ry, rz = _rotate(cw, cx, cy, cz, -ub[UB_D1], s * ub[UB_D2], 0.0)  # eqs. 3.17, 3.18
        out[side, 1, 0], out[side, 1, 1], out[side, 1, 2] = p0x + rx, p0y + ry, p0z + rz
        for seg in range(2):  # upper arm (eq. 3.21), forearm (eq. 3.22): x along the segment
            r = 1 + 2 * side + seg
            w, x, y, z = _canonical(q[r, 0], q[r, 1], q[r, 2], q[r, 3])
            rx, ry, rz = _rotate(w, x, y, z, ub[UB_D3 + seg], 0.0, 0.0)
            out[side, 2 + seg, 0] = out[side, 1 + seg, 0] + rx
            out[side, 2 + seg, 1] = out[side, 1 + seg, 1] + ry
            out[side, 2 + seg, 2] = out[side, 1 + seg, 2] + rz


@njit(cache=True)
def limb_points_kernel(ub, p0x, p0y, p0z, q, out):
    """Chest, shoulder, elbow, wrist per side (2, 4, 3) from the chest point p0 and IMUs ``q`` (5, 4); a status."""
    for i in range(5):
        s = _row_status(q, i)
        if s != OK:
            return s
    _limb_points(ub, p0x, p0y, p0z, q, out)
    return OK


@njit(cache=True, inline="always")
def _upper_body(ub, x, y, fz, q, pts, start, end):
    _limb_points(ub, x, y, fz + ub[UB_CHEST], q, pts)
    start[0, 0], start[0, 1], start[0, 2] = x, y, fz + ub[UB_HIP] + ub[UB_TORSO_R]
    end[0, 0], end[0, 1], end[0, 2] = x, y, fz + ub[UB_STATURE] - ub[UB_TORSO_R]
    for side in range(2):
        for seg in range(2):
            i = 1 + 2 * side + seg
            for c in range(3):
                start[i, c] = pts[side, 1 + seg, c]
                end[i, c] = pts[side, 2 + seg, c]


@njit(cache=True)
def upper_body_kernel(ub, x, y, fz, q, pts, start, end):
    """The five upper-body capsule axes ``start``, ``end`` (5, 3) from the torso axis (x, y), the floor
    height fz and the IMUs ``q`` (5, 4); ``pts`` (2, 4, 3) receives the limb points. A status."""
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(fz)):
        return NONFINITE
    for i in range(5):
        s = _row_status(q, i)
        if s != OK:
            return s
    _upper_body(ub, x, y, fz, q, pts, start, end)
    return OK


@njit(cache=True)
def offset_velocity_update(ub, fz, q, t, last, tau, pts, offsets, last_offsets, velocity):
    """The arm points' offsets from the torso axis and their low-passed rate (fusion of eqs. 3.17-3.22).

    ``offsets`` (2, 5, 3) receives the capsule starts and ends of the pose at torso (0, 0). When
    ``last[1]`` (1: a previous sample exists) and ``t > last[0]``, ``velocity`` (2, 5, 3) moves
    towards ``(offsets - last_offsets) / dt`` by a first-order low-pass of time constant ``tau``
    [s] (gain ``dt / (tau + dt)``). Then ``last_offsets = offsets`` and ``last = (t, 1)``.
    ``q`` (5, 4) must hold checked unit quaternions (``imus_to_base`` output).
    """
    _upper_body(ub, 0.0, 0.0, fz, q, pts, offsets[0], offsets[1])
    if last[1] != 0.0 and t > last[0]:
        dt = t - last[0]
        a = dt / (tau + dt)
        for h in range(2):
            for i in range(5):
                for c in range(3):
                    v = velocity[h, i, c]
                    velocity[h, i, c] = v + a * ((offsets[h, i, c] - last_offsets[h, i, c]) / dt - v)
    for h in range(2):
        for i in range(5):
            for c in range(3):
                last_offsets[h, i, c] = offsets[h, i, c]
    last[0] = t
    last[1] = 1.0


__all__ = ["UB_LEN", "imus_to_base", "upper_body_kernel", "offset_velocity_update"]
