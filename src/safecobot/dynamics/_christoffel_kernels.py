"""Numba kernels for Christoffel symbols of the first kind and the Christoffel-consistent Coriolis matrix.

Index convention (docs/dynamics.md): ``G[k, i, j] = c_ij^k``, torque_k = sum_ij G[k, i, j] qd_i qd_j.
Kernels return a :class:`safecobot._kernel_call.Status`: OK, NONFINITE (non-finite q or qd) or SHAPE
(an input or output of the wrong size).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import OK, SHAPE
from ..kinematics._kernels import check_vec, frames_into
from ..robots._layout import MASS
from ._mass_kernels import com_offset, rotate_inertia_lowrank

# internal API for other packages' kernels (planning) and for the benchmark loop (apps.bench)
__all__ = ["christoffel_from_frames", "christoffel_loop"]


@njit(cache=True)
def link_geometry(P, R, p, X):
    """Per-link base-frame data into X (n, 15): k (0:3), p_c (3:6), h = k x p (6:9), L/2 (9:15, sym6).

    ``L_l = R_l (tr(I_l) E - 2 I_l) R_l^T`` is eq. 5.14; its half is tr(I)/2 E - R I R^T.
    """
    n = R.shape[0]
    for i in range(n):
        kx = R[i, 0, 2]
        ky = R[i, 1, 2]
        kz = R[i, 2, 2]
        X[i, 0] = kx
        X[i, 1] = ky
        X[i, 2] = kz
        r0, r1, r2 = com_offset(R, i, P)
        X[i, 3] = p[i, 0] + r0
        X[i, 4] = p[i, 1] + r1
        X[i, 5] = p[i, 2] + r2
        X[i, 6] = ky * p[i, 2] - kz * p[i, 1]
        X[i, 7] = kz * p[i, 0] - kx * p[i, 2]
        X[i, 8] = kx * p[i, 1] - ky * p[i, 0]
        # R (tr(I)/2 E - I) R^T = tr(I)/2 E - R I R^T (trace is rotation invariant)
        xx, xy, xz, yy, yz, zz = rotate_inertia_lowrank(R, i, P, i)
        ht = 0.5 * (xx + yy + zz)
        X[i, 9] = ht - xx
        X[i, 10] = -xy
        X[i, 11] = -xz
        X[i, 12] = ht - yy
        X[i, 13] = -yz
        X[i, 14] = ht - zz


@njit(cache=True, inline="always")
def sym_mul(X, l, vx, vy, vz):
    """(L_l/2) v for the symmetric 3x3 stored at X[l, 9:15]."""
    return (
        X[l, 9] * vx + X[l, 10] * vy + X[l, 11] * vz,
        X[l, 10] * vx + X[l, 12] * vy + X[l, 13] * vz,
        X[l, 11] * vx + X[l, 13] * vy + X[l, 14] * vz,
    )


@njit(cache=True)
def christoffel_from_frames(P, R, p, G):
    """G (n, n, n) from the base-frame frames R (n, 3, 3), p (n, 3) (thesis sec. 5.2, eqs. 5.44-5.48).

    The thesis' backward recursion, for the pair of unit joint velocities j <= m, sums over the links
    l >= m the half inertial forces and moments (eqs. 5.44-5.45)
        f_l = m_l k_j x (k_m x (p_cl - p_m)),   h_l = 1/2 (L_l k_j) x k_m,
    and c_jm^i is the moment of the sums about joint i along k_i (eqs. 5.46-5.48), for every torque
    index i with threshold max(i, m). With d_l = p_cl - p_m the sums at threshold m have a closed form:
        F = sum f_l = k_j x (k_m x D_m),   H = sum (h_l + d_l x f_l) = (Psi_m k_j) x k_m
    (moments about p_m; d . (k_m x d) = 0 removes the rest), where D_m = sum m_l d_l and
    Psi_m = sum (L_l / 2 + m_l d_l d_l^T) are the first and second moments of the links l >= m about
    p_m, carried down the chain by the parallel-axis shift (O(n) in all). Then, for i < m,
        c_jm^i = k_i . (H + (p_m - p_i) x F) = k_i . H + (k_i x (p_m - p_i)) . F.
    The symbols with i >= m follow from the serial-chain identities instead of further sums:
    dM_ab/dq_c = 0 for c <= min(a, b) gives c_jm^m = 0 and c_ij^m = -c_mj^i for j <= i < m
    (from c_bc^a + c_ac^b = dM_ab/dq_c). So each of the n^2 (n + 1) / 2 distinct symbols costs at most
    one 6-term dot product, and only relative vectors enter (no cancellation of base-frame moments).
    """
    christoffel_into(P, R, p, G, np.empty((R.shape[0], 12)))


@njit(cache=True)
def christoffel_into(P, R, p, G, W):
    """:func:`christoffel_from_frames` with the work array W (n, 12) given: per link m, Psi_m (0:6,
    xx xy xz yy yz zz) and w_m = k_m x D_m (6:9), and e_i = k_i x (p_m - p_i) (9:12) for the current m."""
    n = R.shape[0]
    M = 0.0  # mass of the links beyond the current one
    D0 = D1 = D2 = 0.0  # their first moment about the current origin
    t00 = t01 = t02 = t11 = t12 = t22 = 0.0  # their Psi about the current origin
    for m in range(n - 1, -1, -1):
        if m < n - 1:  # carry the moments of links > m from p_{m+1} to p_m (parallel-axis shift)
            dx = p[m + 1, 0] - p[m, 0]
            dy = p[m + 1, 1] - p[m, 1]
            dz = p[m + 1, 2] - p[m, 2]
            t00 += 2.0 * dx * D0 + M * dx * dx
            t01 += dx * D1 + D0 * dy + M * dx * dy
            t02 += dx * D2 + D0 * dz + M * dx * dz
            t11 += 2.0 * dy * D1 + M * dy * dy
            t12 += dy * D2 + D1 * dz + M * dy * dz
            t22 += 2.0 * dz * D2 + M * dz * dz
            D0 += M * dx
            D1 += M * dy
            D2 += M * dz
        ml = P[m, MASS]
        r0, r1, r2 = com_offset(R, m, P)  # d_m = p_cm - p_m
        # L_m / 2 = tr(I)/2 E - R I R^T (eq. 5.14; the trace is rotation invariant)
        xx, xy, xz, yy, yz, zz = rotate_inertia_lowrank(R, m, P, m)
        ht = 0.5 * (xx + yy + zz)
        t00 += ht - xx + ml * r0 * r0
        t01 += ml * r0 * r1 - xy
        t02 += ml * r0 * r2 - xz
        t11 += ht - yy + ml * r1 * r1
        t12 += ml * r1 * r2 - yz
        t22 += ht - zz + ml * r2 * r2
        D0 += ml * r0
        D1 += ml * r1
        D2 += ml * r2
        M += ml
        kx = R[m, 0, 2]
        ky = R[m, 1, 2]
        kz = R[m, 2, 2]
        W[m, 0] = t00
        W[m, 1] = t01
        W[m, 2] = t02
        W[m, 3] = t11
        W[m, 4] = t12
        W[m, 5] = t22
        W[m, 6] = ky * D2 - kz * D1
        W[m, 7] = kz * D0 - kx * D2
        W[m, 8] = kx * D1 - ky * D0
    for m in range(n):
        kmx = R[m, 0, 2]
        kmy = R[m, 1, 2]
        kmz = R[m, 2, 2]
        a00, a01, a02, a11, a12, a22 = W[m, 0], W[m, 1], W[m, 2], W[m, 3], W[m, 4], W[m, 5]
        wx, wy, wz = W[m, 6], W[m, 7], W[m, 8]
        for i in range(m):  # e_i = k_i x (p_m - p_i)
            ux = p[m, 0] - p[i, 0]
            uy = p[m, 1] - p[i, 1]
            uz = p[m, 2] - p[i, 2]
            W[i, 9] = R[i, 1, 2] * uz - R[i, 2, 2] * uy
            W[i, 10] = R[i, 2, 2] * ux - R[i, 0, 2] * uz
            W[i, 11] = R[i, 0, 2] * uy - R[i, 1, 2] * ux
        for j in range(m + 1):
            kjx = R[j, 0, 2]
            kjy = R[j, 1, 2]
            kjz = R[j, 2, 2]
            bx = a00 * kjx + a01 * kjy + a02 * kjz  # Psi_m k_j
            by = a01 * kjx + a11 * kjy + a12 * kjz
            bz = a02 * kjx + a12 * kjy + a22 * kjz
            Hx = by * kmz - bz * kmy
            Hy = bz * kmx - bx * kmz
            Hz = bx * kmy - by * kmx
            Fx = kjy * wz - kjz * wy
            Fy = kjz * wx - kjx * wz
            Fz = kjx * wy - kjy * wx
            for i in range(m):
                val = R[i, 0, 2] * Hx + R[i, 1, 2] * Hy + R[i, 2, 2] * Hz + W[i, 9] * Fx + W[i, 10] * Fy + W[i, 11] * Fz
                G[i, j, m] = val
                G[i, m, j] = val
            for i in range(j, m):  # c_ij^m = -c_mj^i (j <= i < m)
                val = -G[i, j, m]
                G[m, i, j] = val
                G[m, j, i] = val
            G[m, j, m] = 0.0
            G[m, m, j] = 0.0


@njit(cache=True)
def christoffel_kernel(P, q, G):
    """G (n, n, n), forward kinematics included."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if G.shape[0] != n or G.shape[1] != n or G.shape[2] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    christoffel_into(P, R, p, G, np.empty((n, 12)))
    return OK


@njit(cache=True)
def coriolis_from_frames(P, R, p, qd, C):
    """Christoffel-consistent C (n, n), C[i, j] = sum_m c_jm^i qd_m, in O(n^2) without forming G.

    Summing the recursion of :func:`christoffel_from_frames` over m with weights qd_m: for column j
    and link l >= j the pairs (j, m >= j) contribute through the relative angular velocity
    w_jl = sum_{m=j..l} qd_m k_m and COM velocity v_jl = sum_{m=j..l} qd_m k_m x (p_cl - p_m)
    (eqs. 5.10, 5.16); the pairs (m < j, j) through W_j = sum_{m<j} qd_m k_m:
        f_l = m_l (k_j x v_jl + W_j x (k_j x (p_cl - p_j)))
        h_l = (L_l k_j / 2) x w_jl + (L_l W_j / 2) x k_j
    Prefix sums of qd_m k_m and qd_m k_m x p_m give w_jl and v_jl in O(1).
    """
    n = R.shape[0]
    X = np.empty((n, 15))
    link_geometry(P, R, p, X)
    Wp = np.zeros((n + 1, 3))  # Wp[l+1] = sum_{m<=l} qd_m k_m
    Up = np.zeros((n + 1, 3))  # Up[l+1] = sum_{m<=l} qd_m k_m x p_m
    for l in range(n):
        for r in range(3):
            Wp[l + 1, r] = Wp[l, r] + qd[l] * X[l, r]
            Up[l + 1, r] = Up[l, r] + qd[l] * X[l, 6 + r]
    for j in range(n):
        kjx = X[j, 0]
        kjy = X[j, 1]
        kjz = X[j, 2]
        bx = Wp[j, 0]
        by = Wp[j, 1]
        bz = Wp[j, 2]
        Fx = Fy = Fz = 0.0
        Hx = Hy = Hz = 0.0
        for l in range(n - 1, j - 1, -1):
            ox = Wp[l + 1, 0] - bx
            oy = Wp[l + 1, 1] - by
            oz = Wp[l + 1, 2] - bz
            cx = X[l, 3]
            cy = X[l, 4]
            cz = X[l, 5]
            vx = oy * cz - oz * cy - (Up[l + 1, 0] - Up[j, 0])
            vy = oz * cx - ox * cz - (Up[l + 1, 1] - Up[j, 1])
            vz = ox * cy - oy * cx - (Up[l + 1, 2] - Up[j, 2])
            dx = cx - p[j, 0]
            dy = cy - p[j, 1]
            dz = cz - p[j, 2]
            ux = kjy * dz - kjz * dy  # k_j x (p_cl - p_j)
            uy = kjz * dx - kjx * dz
            uz = kjx * dy - kjy * dx
            ml = P[l, MASS]
            fx = ml * (kjy * vz - kjz * vy + by * uz - bz * uy)
            fy = ml * (kjz * vx - kjx * vz + bz * ux - bx * uz)
            fz = ml * (kjx * vy - kjy * vx + bx * uy - by * ux)
            a0, a1, a2 = sym_mul(X, l, kjx, kjy, kjz)
            e0, e1, e2 = sym_mul(X, l, bx, by, bz)
            Hx += a1 * oz - a2 * oy + e1 * kjz - e2 * kjy + cy * fz - cz * fy
            Hy += a2 * ox - a0 * oz + e2 * kjx - e0 * kjz + cz * fx - cx * fz
            Hz += a0 * oy - a1 * ox + e0 * kjy - e1 * kjx + cx * fy - cy * fx
            Fx += fx
            Fy += fy
            Fz += fz
            if l > j:
                C[l, j] = X[l, 0] * Hx + X[l, 1] * Hy + X[l, 2] * Hz - X[l, 6] * Fx - X[l, 7] * Fy - X[l, 8] * Fz
        for i in range(j + 1):
            C[i, j] = X[i, 0] * Hx + X[i, 1] * Hy + X[i, 2] * Hz - X[i, 6] * Fx - X[i, 7] * Fy - X[i, 8] * Fz


@njit(cache=True)
def coriolis_kernel(P, q, qd, C):
    """Christoffel-consistent Coriolis matrix C (n, n), forward kinematics included."""
    n = P.shape[0]
    status = check_vec(q, n) or check_vec(qd, n)
    if status:
        return status
    if C.shape[0] != n or C.shape[1] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    coriolis_from_frames(P, R, p, qd, C)
    return OK


@njit(cache=True)
def mass_matrix_derivative_kernel(P, q, qd, Md):
    """dM/dt (n, n) = C + C^T (the Christoffel identity c_ij^k + c_ik^j = dM_kj/dq_i)."""
    status = coriolis_kernel(P, q, qd, Md)
    if status != OK:
        return status
    n = q.shape[0]
    for i in range(n):
        Md[i, i] *= 2.0
        for j in range(i):
            s = Md[i, j] + Md[j, i]
            Md[i, j] = s
            Md[j, i] = s
    return OK


@njit(cache=True)
def christoffel_loop(P, q, G, count):
    """``count`` Christoffel evaluations in one kernel (benchmarks)."""
    for _ in range(count):
        christoffel_kernel(P, q, G)
    return G[0, 0, 0]
