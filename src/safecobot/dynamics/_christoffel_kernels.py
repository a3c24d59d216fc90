"""Numba kernels for Christoffel symbols of the first kind and the Christoffel-consistent Coriolis matrix.

Index convention (DESIGN.md): ``G[k, i, j] = c_ij^k``, torque_k = sum_ij G[k, i, j] qd_i qd_j.
Kernels return 0 (ok) or 1 (non-finite input).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kinematics._kernels import OK, check_vec, frames_into
from ..robots._layout import MASS
from ._mass_kernels import com_offset, rotate_inertia_lowrank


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
    """G (n, n, n) by the backward recursion on half-inertial forces and moments (thesis sec. 5.2).

    For each joint pair j <= m and each link l >= m (eqs. 5.44-5.45):
        f_l = m_l k_j x (k_m x (p_cl - p_m)),   h_l = 1/2 (L_l k_j) x k_m.
    Accumulating from l = n down, F = sum f_l and H_O = sum (h_l + p_cl x f_l) (moments about the
    base origin) give, for the torque index i with threshold max(i, m) (eqs. 5.46-5.48),
        c_jm^i = k_i . (H_O - p_i x F) = k_i . H_O - (k_i x p_i) . F,
    so each symbol costs 6 multiplications once the sums are formed.
    """
    n = R.shape[0]
    X = np.empty((n, 15))
    link_geometry(P, R, p, X)
    # V[l, m] = m_l k_m x (p_cl - p_m) (m <= l): the COM momentum of link l per unit qd_m
    VL = np.empty((n, n, 6))  # [l, m, 0:3] = V, [l, j, 3:6] = Lk (one allocation)
    for l in range(n):
        ml = P[l, MASS]
        for m in range(l + 1):
            dx = X[l, 3] - p[m, 0]
            dy = X[l, 4] - p[m, 1]
            dz = X[l, 5] - p[m, 2]
            VL[l, m, 0] = ml * (X[m, 1] * dz - X[m, 2] * dy)
            VL[l, m, 1] = ml * (X[m, 2] * dx - X[m, 0] * dz)
            VL[l, m, 2] = ml * (X[m, 0] * dy - X[m, 1] * dx)
            # Lk[l, j] = (L_l / 2) k_j (j <= l)
            a0, a1, a2 = sym_mul(X, l, X[m, 0], X[m, 1], X[m, 2])
            VL[l, m, 3] = a0
            VL[l, m, 4] = a1
            VL[l, m, 5] = a2
    for m in range(n):
        kmx = X[m, 0]
        kmy = X[m, 1]
        kmz = X[m, 2]
        for j in range(m + 1):
            kjx = X[j, 0]
            kjy = X[j, 1]
            kjz = X[j, 2]
            Fx = Fy = Fz = 0.0
            Hx = Hy = Hz = 0.0
            for l in range(n - 1, m - 1, -1):
                vx = VL[l, m, 0]
                vy = VL[l, m, 1]
                vz = VL[l, m, 2]
                fx = kjy * vz - kjz * vy
                fy = kjz * vx - kjx * vz
                fz = kjx * vy - kjy * vx
                Fx += fx
                Fy += fy
                Fz += fz
                ax = VL[l, j, 3]
                ay = VL[l, j, 4]
                az = VL[l, j, 5]
                cx = X[l, 3]
                cy = X[l, 4]
                cz = X[l, 5]
                Hx += ay * kmz - az * kmy + cy * fz - cz * fy
                Hy += az * kmx - ax * kmz + cz * fx - cx * fz
                Hz += ax * kmy - ay * kmx + cx * fy - cy * fx
                if l > m:
                    val = X[l, 0] * Hx + X[l, 1] * Hy + X[l, 2] * Hz - X[l, 6] * Fx - X[l, 7] * Fy - X[l, 8] * Fz
                    G[l, j, m] = val
                    G[l, m, j] = val
            for i in range(m + 1):
                val = X[i, 0] * Hx + X[i, 1] * Hy + X[i, 2] * Hz - X[i, 6] * Fx - X[i, 7] * Fy - X[i, 8] * Fz
                G[i, j, m] = val
                G[i, m, j] = val


@njit(cache=True)
def christoffel_kernel(P, q, G):
    """G (n, n, n), forward kinematics included."""
    status = check_vec(q, P.shape[0])
    if status:
        return status
    n = q.shape[0]
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    christoffel_from_frames(P, R, p, G)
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
    n = q.shape[0]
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
