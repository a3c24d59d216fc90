"""Numba kernels for forward kinematics and Jacobians (scalar arithmetic, no temporaries).

All kernels take the model's packed per-link array ``P`` (see ``robots._layout``) and return a
status of :class:`safecobot._kernel_call.Status`: OK, NONFINITE (an input holds NaN or infinity) or
SHAPE (an input or output length disagrees with the model). Frames are base-frame rotations
``R[i]`` (3x3) and origins ``p[i]`` (3,) of frame i+1 (0-based arrays, link numbers 1..n).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import NONFINITE, OK, SHAPE
from ..robots._layout import CA, SA, A, D

# internal API for other packages' kernels (control, planning and sim compile these in)
__all__ = [
    "all_finite",
    "capsules_from_frames",
    "check_vec",
    "frames_into",
    "jacobian_from_frames",
    "tcp_from_frames",
]


@njit(cache=True, inline="always")
def all_finite(x) -> bool:
    """True when every entry of the 1-D array x is finite (x - x is NaN for NaN and inf)."""
    for i in range(x.shape[0]):  # noqa: SIM110 - a generator inside all() does not compile in nopython mode
        if x[i] - x[i] != 0.0:
            return False
    return True


@njit(cache=True, inline="always")
def check_vec(x, n):
    """Status of a vector argument: SHAPE when its length is not n, NONFINITE, or OK."""
    if x.shape[0] != n:
        return SHAPE
    if not all_finite(x):
        return NONFINITE
    return OK


@njit(cache=True)
def frames_into(P, q, R, p):
    """Fill R (n, 3, 3) and p (n, 3) with the base-frame pose of frames 1..n (eq. 2.2, modified DH).

    ``T_i = T_{i-1} RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i)``: the columns of R_{i-1} are
    first rotated about x by alpha_i, then about the new z by q_i (30 multiplications per link).
    """
    n = q.shape[0]
    # previous frame: identity at the base
    r00, r01, r02 = 1.0, 0.0, 0.0
    r10, r11, r12 = 0.0, 1.0, 0.0
    r20, r21, r22 = 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    for i in range(n):
        ca = P[i, CA]
        sa = P[i, SA]
        a = P[i, A]
        d = P[i, D]
        cq = np.cos(q[i])
        sq = np.sin(q[i])
        # x-axis unchanged by RotX; y', z' after RotX(alpha)
        y0 = ca * r01 + sa * r02
        y1 = ca * r11 + sa * r12
        y2 = ca * r21 + sa * r22
        z0 = -sa * r01 + ca * r02
        z1 = -sa * r11 + ca * r12
        z2 = -sa * r21 + ca * r22
        # origin: p + a x_{i-1} + d z'
        px = px + a * r00 + d * z0
        py = py + a * r10 + d * z1
        pz = pz + a * r20 + d * z2
        # RotZ(q): x'' = cq x + sq y', y'' = -sq x + cq y'
        n00 = cq * r00 + sq * y0
        n10 = cq * r10 + sq * y1
        n20 = cq * r20 + sq * y2
        n01 = -sq * r00 + cq * y0
        n11 = -sq * r10 + cq * y1
        n21 = -sq * r20 + cq * y2
        r00, r10, r20 = n00, n10, n20
        r01, r11, r21 = n01, n11, n21
        r02, r12, r22 = z0, z1, z2
        R[i, 0, 0] = r00
        R[i, 0, 1] = r01
        R[i, 0, 2] = r02
        R[i, 1, 0] = r10
        R[i, 1, 1] = r11
        R[i, 1, 2] = r12
        R[i, 2, 0] = r20
        R[i, 2, 1] = r21
        R[i, 2, 2] = r22
        p[i, 0] = px
        p[i, 1] = py
        p[i, 2] = pz


@njit(cache=True)
def link_frames_kernel(P, q, out):
    """out (n, 4, 4): homogeneous base -> frame i transforms."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if out.shape[0] != n or out.shape[1] != 4 or out.shape[2] != 4:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    for i in range(n):
        for r in range(3):
            for c in range(3):
                out[i, r, c] = R[i, r, c]
            out[i, r, 3] = p[i, r]
            out[i, 3, r] = 0.0
        out[i, 3, 3] = 1.0
    return OK


@njit(cache=True)
def capsule_table_kernel(P, q, caps, out):
    """out (k, 7): capsule rows (link, start, end, radius) of ``caps`` (k, 8) moved to the base frame at q.

    Row layout of out: start (3), end (3), radius; link 0 is the fixed base (identity).
    """
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if out.shape[0] != caps.shape[0] or out.shape[1] != 7:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    capsules_from_frames(R, p, caps, out)
    return OK


@njit(cache=True)
def capsules_from_frames(R, p, caps, out):
    """out (k, 7): the capsule rows ``caps`` (k, 8) (link, start, end in the link frame, radius) moved to
    the base frame with the link frames R (n, 3, 3), p (n, 3); link 0 is the base itself."""
    for c in range(caps.shape[0]):
        i = int(caps[c, 0]) - 1
        for e in range(2):  # start, end
            x, y, z = caps[c, 1 + 3 * e], caps[c, 2 + 3 * e], caps[c, 3 + 3 * e]
            if i < 0:  # on the base: already in the base frame
                out[c, 3 * e], out[c, 3 * e + 1], out[c, 3 * e + 2] = x, y, z
                continue
            for r in range(3):
                out[c, 3 * e + r] = R[i, r, 0] * x + R[i, r, 1] * y + R[i, r, 2] * z + p[i, r]
        out[c, 6] = caps[c, 7]


@njit(cache=True, inline="always")
def tcp_from_frames(R, p, tcp, out):
    """out (4, 4) = T_n @ tcp, from the frames of frames_into."""
    k = R.shape[0] - 1
    for r in range(3):
        for c in range(4):
            s = 0.0
            for m in range(3):
                s += R[k, r, m] * tcp[m, c]
            out[r, c] = s
        out[r, 3] += p[k, r]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def tcp_pose_kernel(P, q, tcp, out):
    """out (4, 4): base -> TCP, i.e. T_n @ tcp (tcp = flange @ tool)."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if out.shape[0] != 4 or out.shape[1] != 4:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    tcp_from_frames(R, p, tcp, out)
    return OK


@njit(cache=True, inline="always")
def jacobian_from_frames(R, p, k, x, y, z, out):
    """out (6, n): Jacobian [v; w] of the base-frame point (x, y, z) moving with frame k+1 (0-based k).

    Column j (j <= k) is ``[k_j x (p - p_j); k_j]`` (eqs. 2.3-2.4); later columns are zero.
    """
    n = R.shape[0]
    for j in range(n):
        if j <= k:
            kx = R[j, 0, 2]
            ky = R[j, 1, 2]
            kz = R[j, 2, 2]
            dx = x - p[j, 0]
            dy = y - p[j, 1]
            dz = z - p[j, 2]
            out[0, j] = ky * dz - kz * dy
            out[1, j] = kz * dx - kx * dz
            out[2, j] = kx * dy - ky * dx
            out[3, j] = kx
            out[4, j] = ky
            out[5, j] = kz
        else:
            for r in range(6):
                out[r, j] = 0.0


@njit(cache=True)
def jacobian_kernel(P, q, link, point, out):
    """out (6, n): geometric Jacobian in the base frame of ``point`` (3,) fixed in frame ``link`` (1..n).

    The caller guarantees 1 <= link <= n (the wrapper checks a link it is given).
    """
    n = P.shape[0]
    status = check_vec(q, n) or check_vec(point, 3)
    if status:
        return status
    if out.shape[0] != 6 or out.shape[1] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    k = link - 1
    x = p[k, 0] + R[k, 0, 0] * point[0] + R[k, 0, 1] * point[1] + R[k, 0, 2] * point[2]
    y = p[k, 1] + R[k, 1, 0] * point[0] + R[k, 1, 1] * point[1] + R[k, 1, 2] * point[2]
    z = p[k, 2] + R[k, 2, 0] * point[0] + R[k, 2, 1] * point[1] + R[k, 2, 2] * point[2]
    jacobian_from_frames(R, p, k, x, y, z, out)
    return OK


@njit(cache=True)
def tcp_pose_jacobian_kernel(P, q, tcp, T_out, J_out):
    """T_out (4, 4) base -> TCP and J_out (6, n) TCP Jacobian from one forward pass (for IK)."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if T_out.shape[0] != 4 or T_out.shape[1] != 4 or J_out.shape[0] != 6 or J_out.shape[1] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    tcp_from_frames(R, p, tcp, T_out)
    k = n - 1
    jacobian_from_frames(R, p, k, T_out[0, 3], T_out[1, 3], T_out[2, 3], J_out)
    return OK
