"""Numba kernels for inverse dynamics (RNEA), gravity torques and forward dynamics.

Base-frame formulation on the frames of ``frames_into``; ``g`` is the gravity vector (3,) in
the base frame. Kernels return a :class:`safecobot._kernel_call.Status`: OK, NONFINITE (a non-finite
joint vector), SHAPE (a vector of the wrong length) or SINGULAR (a mass matrix that is not
numerically positive definite).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import OK, SHAPE, SINGULAR
from ..kinematics._kernels import check_vec, frames_into
from ..robots._layout import MASS
from ._mass_kernels import com_offset, gdahj_from_frames, rotate_inertia_lowrank

# internal API for other packages' kernels (planning and sim compile these in)
__all__ = ["gravity_kernel", "inverse_dynamics_kernel", "rnea_from_frames"]


@njit(cache=True)
def rnea_from_frames(P, R, p, qd, qdd, g, tau):
    """tau (n,) = M qdd + C qd + g(q) by the recursive Newton-Euler algorithm.

    Forward pass (origin i moves with link i-1): a_i = a_{i-1} + wd_{i-1} x dp + w_{i-1} x (w_{i-1} x dp),
    w_i = w_{i-1} + qd_i k_i, wd_i = wd_{i-1} + qdd_i k_i + w_{i-1} x qd_i k_i, with a_0 = -g so
    gravity enters as a base acceleration. Backward pass: f_i = m_i a_ci + f_{i+1},
    n_i = I_i wd_i + w_i x I_i w_i + r_i x m_i a_ci + n_{i+1} + l_i x f_{i+1}, tau_i = k_i . n_i.
    """
    n = R.shape[0]
    F = np.empty((n, 9))  # per link: m a_c (0:3), N about the COM (3:6), r (6:9)
    wx = wy = wz = 0.0
    ax = -g[0]
    ay = -g[1]
    az = -g[2]
    bx = by = bz = 0.0  # angular acceleration
    ox = oy = oz = 0.0  # previous origin
    for i in range(n):
        dx = p[i, 0] - ox
        dy = p[i, 1] - oy
        dz = p[i, 2] - oz
        # origin acceleration
        cx_ = wy * dz - wz * dy
        cy_ = wz * dx - wx * dz
        cz_ = wx * dy - wy * dx
        ax += by * dz - bz * dy + wy * cz_ - wz * cy_
        ay += bz * dx - bx * dz + wz * cx_ - wx * cz_
        az += bx * dy - by * dx + wx * cy_ - wy * cx_
        kx = R[i, 0, 2]
        ky = R[i, 1, 2]
        kz = R[i, 2, 2]
        # wd_i = wd + qdd k + w x (qd k)
        bx += qdd[i] * kx + qd[i] * (wy * kz - wz * ky)
        by += qdd[i] * ky + qd[i] * (wz * kx - wx * kz)
        bz += qdd[i] * kz + qd[i] * (wx * ky - wy * kx)
        wx += qd[i] * kx
        wy += qd[i] * ky
        wz += qd[i] * kz
        r0, r1, r2 = com_offset(R, i, P)
        e0 = wy * r2 - wz * r1
        e1 = wz * r0 - wx * r2
        e2 = wx * r1 - wy * r0
        m = P[i, MASS]
        F[i, 0] = m * (ax + by * r2 - bz * r1 + wy * e2 - wz * e1)
        F[i, 1] = m * (ay + bz * r0 - bx * r2 + wz * e0 - wx * e2)
        F[i, 2] = m * (az + bx * r1 - by * r0 + wx * e1 - wy * e0)
        xx, xy, xz, yy, yz, zz = rotate_inertia_lowrank(R, i, P, i)
        iw0 = xx * wx + xy * wy + xz * wz
        iw1 = xy * wx + yy * wy + yz * wz
        iw2 = xz * wx + yz * wy + zz * wz
        F[i, 3] = xx * bx + xy * by + xz * bz + wy * iw2 - wz * iw1
        F[i, 4] = xy * bx + yy * by + yz * bz + wz * iw0 - wx * iw2
        F[i, 5] = xz * bx + yz * by + zz * bz + wx * iw1 - wy * iw0
        F[i, 6] = r0
        F[i, 7] = r1
        F[i, 8] = r2
        ox = p[i, 0]
        oy = p[i, 1]
        oz = p[i, 2]
    fx = fy = fz = 0.0  # force from link i+1 on link i
    nx = ny = nz = 0.0  # moment about p_{i+1}
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            lx = p[i + 1, 0] - p[i, 0]
            ly = p[i + 1, 1] - p[i, 1]
            lz = p[i + 1, 2] - p[i, 2]
            nx += ly * fz - lz * fy
            ny += lz * fx - lx * fz
            nz += lx * fy - ly * fx
        r0 = F[i, 6]
        r1 = F[i, 7]
        r2 = F[i, 8]
        nx += F[i, 3] + r1 * F[i, 2] - r2 * F[i, 1]
        ny += F[i, 4] + r2 * F[i, 0] - r0 * F[i, 2]
        nz += F[i, 5] + r0 * F[i, 1] - r1 * F[i, 0]
        fx += F[i, 0]
        fy += F[i, 1]
        fz += F[i, 2]
        tau[i] = R[i, 0, 2] * nx + R[i, 1, 2] * ny + R[i, 2, 2] * nz


@njit(cache=True)
def inverse_dynamics_kernel(P, q, qd, qdd, g, tau):
    """tau (n,) by RNEA, forward kinematics included."""
    n = P.shape[0]
    status = check_vec(q, n) or check_vec(qd, n) or check_vec(qdd, n)
    if status:
        return status
    if tau.shape[0] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    rnea_from_frames(P, R, p, qd, qdd, g, tau)
    return OK


@njit(cache=True)
def gravity_kernel(P, q, g, tau):
    """tau_j = k_j . ((S_j - m_j^tot p_j) x (-g)), S_j = sum_{i>=j} m_i p_ci (O(n), backward)."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if tau.shape[0] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    sx = sy = sz = 0.0
    mt = 0.0
    for i in range(n - 1, -1, -1):
        m = P[i, MASS]
        r0, r1, r2 = com_offset(R, i, P)
        sx += m * (p[i, 0] + r0)
        sy += m * (p[i, 1] + r1)
        sz += m * (p[i, 2] + r2)
        mt += m
        ux = sx - mt * p[i, 0]
        uy = sy - mt * p[i, 1]
        uz = sz - mt * p[i, 2]
        # u x (-g)
        tx = -(uy * g[2] - uz * g[1])
        ty = -(uz * g[0] - ux * g[2])
        tz = -(ux * g[1] - uy * g[0])
        tau[i] = R[i, 0, 2] * tx + R[i, 1, 2] * ty + R[i, 2, 2] * tz
    return OK


@njit(cache=True)
def cholesky_solve_inplace(M, b):
    """Solve M x = b for symmetric positive-definite M (overwritten by its Cholesky factor); x -> b."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        if not s > 0.0:
            return SINGULAR
        d = np.sqrt(s)
        M[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= M[i, k] * b[k]
        b[i] = s / M[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= M[k, i] * b[k]
        b[i] = s / M[i, i]
    return OK


@njit(cache=True)
def forward_dynamics_kernel(P, q, qd, tau, g, qdd):
    """qdd (n,) = M(q)^-1 (tau - C qd - g(q)): GDAHJ + RNEA bias + Cholesky (O(n^3))."""
    n = P.shape[0]
    status = check_vec(q, n) or check_vec(qd, n) or check_vec(tau, n)
    if status:
        return status
    if qdd.shape[0] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    zero = np.zeros(n)
    rnea_from_frames(P, R, p, qd, zero, g, qdd)  # bias torques into qdd
    for i in range(n):
        qdd[i] = tau[i] - qdd[i]
    M = np.empty((n, n))
    gdahj_from_frames(P, R, p, M, np.empty((12, n)))
    return cholesky_solve_inplace(M, qdd)
