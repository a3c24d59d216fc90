"""Numba kernels for the joint-space inertia matrix: GDAHJ (thesis sec. 5.1) and CRBA (baseline).

Scalar 3x3 arithmetic throughout: tiny temporary arrays and ``@`` on 3x3 blocks cost more than
the arithmetic itself inside Numba. Kernels return a :class:`safecobot._kernel_call.Status`: OK,
NONFINITE (non-finite q) or SHAPE (q or M of the wrong size).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import OK, SHAPE
from ..kinematics._kernels import check_vec, frames_into
from ..robots._layout import (
    CA,
    CX,
    CY,
    CZ,
    LMIN,
    MASS,
    MCX,
    MCY,
    MCZ,
    OXX,
    OXY,
    OXZ,
    OYY,
    OYZ,
    OZZ,
    Q00,
    Q01,
    Q10,
    Q11,
    Q20,
    Q21,
    SA,
    SIGMA,
)
from ..robots._layout import A as DH_A
from ..robots._layout import D as DH_D

# internal API for other packages' kernels (planning) and for the benchmark loops (apps.bench)
__all__ = ["crba_loop", "crba_trig_loop", "gdahj_frames_loop", "gdahj_from_frames", "gdahj_loop"]


@njit(cache=True, inline="always")
def com_offset(R, k, P):
    """r_k = R_k c_k (3 floats): link k's COM relative to the frame-k origin, base axes [m]."""
    cx = P[k, CX]
    cy = P[k, CY]
    cz = P[k, CZ]
    return (
        R[k, 0, 0] * cx + R[k, 0, 1] * cy + R[k, 0, 2] * cz,
        R[k, 1, 0] * cx + R[k, 1, 1] * cy + R[k, 1, 2] * cz,
        R[k, 2, 0] * cx + R[k, 2, 1] * cy + R[k, 2, 2] * cz,
    )


@njit(cache=True, inline="always")
def rotate_inertia_lowrank(R, k, P, i):
    """R_k I_i R_k^T (xx, xy, xz, yy, yz, zz): link i's inertia about its COM in the base frame.

    From the packed split I = lmin E + Q Q^T: S = R Q (3x2), then S S^T + lmin E (30 multiplications).
    """
    q00 = P[i, Q00]
    q01 = P[i, Q01]
    q10 = P[i, Q10]
    q11 = P[i, Q11]
    q20 = P[i, Q20]
    q21 = P[i, Q21]
    s00 = R[k, 0, 0] * q00 + R[k, 0, 1] * q10 + R[k, 0, 2] * q20
    s01 = R[k, 0, 0] * q01 + R[k, 0, 1] * q11 + R[k, 0, 2] * q21
    s10 = R[k, 1, 0] * q00 + R[k, 1, 1] * q10 + R[k, 1, 2] * q20
    s11 = R[k, 1, 0] * q01 + R[k, 1, 1] * q11 + R[k, 1, 2] * q21
    s20 = R[k, 2, 0] * q00 + R[k, 2, 1] * q10 + R[k, 2, 2] * q20
    s21 = R[k, 2, 0] * q01 + R[k, 2, 1] * q11 + R[k, 2, 2] * q21
    lm = P[i, LMIN]
    return (
        s00 * s00 + s01 * s01 + lm,
        s00 * s10 + s01 * s11,
        s00 * s20 + s01 * s21,
        s10 * s10 + s11 * s11 + lm,
        s10 * s20 + s11 * s21,
        s20 * s20 + s21 * s21 + lm,
    )


@njit(cache=True)
def gdahj_from_frames(P, R, p, M, W):
    """GDAHJ mass matrix from base-frame frames R (n, 3, 3), p (n, 3) into M (n, n); W (12, n) is scratch.

    O(n) backward pass, k = n..1 (thesis eqs. 5.23-5.28 in the closed form of the reference code):
        E_k = sum_{l>=k} R_l I_l R_l^T
        C_k = C_{k+1} - m_k [r_k]x [p_ck]x - [l_k]x [s_k]x,   l_k = p_{k+1} - p_k, s_k = sum_{l>k} m_l p_cl
        D_k = D_{k+1} - m_k r_k - sigma_k l_k,                 sigma_k = sum_{l>k} m_l
        f_k = (C_k + E_k)^T k_k,  g_k = k_k x D_k,  h_k = k_k x p_k
    then the only O(n^2) work (Algorithm 5.1, eq. 5.31): M_ij = k_j . f_i + h_j . g_i for j <= i,
    i.e. 6 multiplications and 5 additions per element, 3n^2 + 3n mul and 2.5n^2 + 2.5n add in all.
    """
    n = R.shape[0]
    # W (12, n) workspace: rows k (0:3), h (3:6), f (6:9), g (9:12); links along the row for SIMD
    q00 = q01 = q02 = q10 = q11 = q12 = q20 = q21 = q22 = 0.0  # C_k + E_k
    D0 = D1 = D2 = 0.0
    s0 = s1 = s2 = 0.0
    for k in range(n - 1, -1, -1):
        m = P[k, MASS]
        r0, r1, r2 = com_offset(R, k, P)
        pc0 = p[k, 0] + r0
        pc1 = p[k, 1] + r1
        pc2 = p[k, 2] + r2
        if k < n - 1:
            l0 = p[k + 1, 0] - p[k, 0]
            l1 = p[k + 1, 1] - p[k, 1]
            l2 = p[k + 1, 2] - p[k, 2]
        else:
            l0 = l1 = l2 = 0.0
        xx, xy, xz, yy, yz, zz = rotate_inertia_lowrank(R, k, P, k)
        # A_k = -m pc r^T + m (r.pc) E - s l^T + (l.s) E   ([a]x[b]x = b a^T - (a.b) E)
        diag = m * (r0 * pc0 + r1 * pc1 + r2 * pc2) + (l0 * s0 + l1 * s1 + l2 * s2)
        q00 += xx + diag - m * pc0 * r0 - s0 * l0
        q01 += xy - m * pc0 * r1 - s0 * l1
        q02 += xz - m * pc0 * r2 - s0 * l2
        q10 += xy - m * pc1 * r0 - s1 * l0
        q11 += yy + diag - m * pc1 * r1 - s1 * l1
        q12 += yz - m * pc1 * r2 - s1 * l2
        q20 += xz - m * pc2 * r0 - s2 * l0
        q21 += yz - m * pc2 * r1 - s2 * l1
        q22 += zz + diag - m * pc2 * r2 - s2 * l2
        sig = P[k, SIGMA]
        D0 -= m * r0 + sig * l0
        D1 -= m * r1 + sig * l1
        D2 -= m * r2 + sig * l2
        kx = R[k, 0, 2]
        ky = R[k, 1, 2]
        kz = R[k, 2, 2]
        W[0, k] = kx
        W[1, k] = ky
        W[2, k] = kz
        W[3, k] = ky * p[k, 2] - kz * p[k, 1]
        W[4, k] = kz * p[k, 0] - kx * p[k, 2]
        W[5, k] = kx * p[k, 1] - ky * p[k, 0]
        W[6, k] = q00 * kx + q10 * ky + q20 * kz
        W[7, k] = q01 * kx + q11 * ky + q21 * kz
        W[8, k] = q02 * kx + q12 * ky + q22 * kz
        W[9, k] = ky * D2 - kz * D1
        W[10, k] = kz * D0 - kx * D2
        W[11, k] = kx * D1 - ky * D0
        s0 += m * pc0
        s1 += m * pc1
        s2 += m * pc2
    gdahj_fill(W, M)


@njit(cache=True, inline="always")
def gdahj_fill(W, M):
    """Algorithm 5.1, the only O(n^2) part: M_ij = M_ji = k_j . f_i + h_j . g_i for j <= i.

    ``W[:, i]`` holds k_i, h_i, f_i, g_i (one quantity per row: the inner loop over j reads
    contiguously). Each entry costs 6 multiplications and 5 additions, so the fill is exactly
    (3n^2 + 3n) mul + (2.5n^2 + 2.5n) add (tests count them).
    """
    n = W.shape[1]
    for i in range(n):
        f0 = W[6, i]
        f1 = W[7, i]
        f2 = W[8, i]
        g0 = W[9, i]
        g1 = W[10, i]
        g2 = W[11, i]
        for j in range(i + 1):
            v = W[0, j] * f0 + W[1, j] * f1 + W[2, j] * f2 + W[3, j] * g0 + W[4, j] * g1 + W[5, j] * g2
            M[i, j] = v
            M[j, i] = v


@njit(cache=True)
def mass_matrix_gdahj_kernel(P, q, M):
    """M (n, n) by GDAHJ, forward kinematics included."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if M.shape[0] != n or M.shape[1] != n:
        return SHAPE
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    frames_into(P, q, R, p)
    gdahj_from_frames(P, R, p, M, np.empty((12, n)))
    return OK


@njit(cache=True)
def mass_matrix_crba_kernel(P, q, M):
    """M (n, n) by Featherstone's composite-rigid-body algorithm in link-local frames (cos/sin included)."""
    n = P.shape[0]
    status = check_vec(q, n)
    if status:
        return status
    if M.shape[0] != n or M.shape[1] != n:
        return SHAPE
    cs = np.empty((n, 2))
    for i in range(n):
        cs[i, 0] = np.cos(q[i])
        cs[i, 1] = np.sin(q[i])
    crba_from_trig(P, cs, M, np.empty((n, 10)))
    return OK


@njit(cache=True)
def crba_from_trig(P, cs, M, C):
    """CRBA from cs (n, 2) = (cos q_i, sin q_i) into M (n, n); C (n, 10) is scratch.

    Composite inertias are kept about each frame origin, in that frame, as (I_O, h = m c, m) and
    carried to the parent through ``A_i = RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i)``;
    column i is the wrench of composite i under a unit rotation of joint i, carried down the chain.
    """
    n = cs.shape[0]
    for i in range(n):
        C[i, 0] = P[i, OXX]
        C[i, 1] = P[i, OXY]
        C[i, 2] = P[i, OXZ]
        C[i, 3] = P[i, OYY]
        C[i, 4] = P[i, OYZ]
        C[i, 5] = P[i, OZZ]
        C[i, 6] = P[i, MCX]
        C[i, 7] = P[i, MCY]
        C[i, 8] = P[i, MCZ]
        C[i, 9] = P[i, MASS]
    for i in range(n - 1, 0, -1):
        ca = P[i, CA]
        sa = P[i, SA]
        cq = cs[i, 0]
        sq = cs[i, 1]
        # rotation of frame i in frame i-1: RotX(alpha) RotZ(q); origin (a, -sa d, ca d)
        a00 = cq
        a01 = -sq
        a02 = 0.0
        a10 = ca * sq
        a11 = ca * cq
        a12 = -sa
        a20 = sa * sq
        a21 = sa * cq
        a22 = ca
        px = P[i, DH_A]
        py = -sa * P[i, DH_D]
        pz = ca * P[i, DH_D]
        ixx = C[i, 0]
        ixy = C[i, 1]
        ixz = C[i, 2]
        iyy = C[i, 3]
        iyz = C[i, 4]
        izz = C[i, 5]
        hx = C[i, 6]
        hy = C[i, 7]
        hz = C[i, 8]
        m = C[i, 9]
        # T = A I
        t00 = a00 * ixx + a01 * ixy + a02 * ixz
        t01 = a00 * ixy + a01 * iyy + a02 * iyz
        t02 = a00 * ixz + a01 * iyz + a02 * izz
        t10 = a10 * ixx + a11 * ixy + a12 * ixz
        t11 = a10 * ixy + a11 * iyy + a12 * iyz
        t12 = a10 * ixz + a11 * iyz + a12 * izz
        t20 = a20 * ixx + a21 * ixy + a22 * ixz
        t21 = a20 * ixy + a21 * iyy + a22 * iyz
        t22 = a20 * ixz + a21 * iyz + a22 * izz
        # y = A h
        y0 = a00 * hx + a01 * hy + a02 * hz
        y1 = a10 * hx + a11 * hy + a12 * hz
        y2 = a20 * hx + a21 * hy + a22 * hz
        pp = px * px + py * py + pz * pz
        py_ = px * y0 + py * y1 + pz * y2
        dg = m * pp + 2.0 * py_
        # I' = A I A^T + m((p.p)E - p p^T) - (y p^T + p y^T) + 2 (p.y) E
        C[i - 1, 0] += t00 * a00 + t01 * a01 + t02 * a02 + dg - m * px * px - 2.0 * y0 * px
        C[i - 1, 1] += t00 * a10 + t01 * a11 + t02 * a12 - m * px * py - (y0 * py + px * y1)
        C[i - 1, 2] += t00 * a20 + t01 * a21 + t02 * a22 - m * px * pz - (y0 * pz + px * y2)
        C[i - 1, 3] += t10 * a10 + t11 * a11 + t12 * a12 + dg - m * py * py - 2.0 * y1 * py
        C[i - 1, 4] += t10 * a20 + t11 * a21 + t12 * a22 - m * py * pz - (y1 * pz + py * y2)
        C[i - 1, 5] += t20 * a20 + t21 * a21 + t22 * a22 + dg - m * pz * pz - 2.0 * y2 * pz
        C[i - 1, 6] += y0 + m * px
        C[i - 1, 7] += y1 + m * py
        C[i - 1, 8] += y2 + m * pz
        C[i - 1, 9] += m
    for i in range(n):
        # wrench of composite i for a unit rotation about z_i: moment I_O z, force z x h
        n0 = C[i, 2]
        n1 = C[i, 4]
        n2 = C[i, 5]
        f0 = -C[i, 7]
        f1 = C[i, 6]
        f2 = 0.0
        M[i, i] = n2
        for j in range(i, 0, -1):
            ca = P[j, CA]
            sa = P[j, SA]
            cq = cs[j, 0]
            sq = cs[j, 1]
            px = P[j, DH_A]
            py = -sa * P[j, DH_D]
            pz = ca * P[j, DH_D]
            # rotate f and n by RotZ(q) then RotX(alpha)
            u0 = cq * f0 - sq * f1
            u1 = sq * f0 + cq * f1
            f0 = u0
            f1 = ca * u1 - sa * f2
            f2 = sa * u1 + ca * f2
            w0 = cq * n0 - sq * n1
            w1 = sq * n0 + cq * n1
            n0 = w0
            n1 = ca * w1 - sa * n2
            n2 = sa * w1 + ca * n2
            # moment about the parent origin: n + p x f
            n0 += py * f2 - pz * f1
            n1 += pz * f0 - px * f2
            n2 += px * f1 - py * f0
            M[i, j - 1] = n2
            M[j - 1, i] = n2


@njit(cache=True)
def gdahj_loop(P, q, M, count):
    """``count`` GDAHJ evaluations in one kernel (benchmarks: kernel time without Python dispatch)."""
    for _ in range(count):
        mass_matrix_gdahj_kernel(P, q, M)
    return M[0, 0]


@njit(cache=True)
def crba_loop(P, q, M, count):
    """``count`` CRBA evaluations in one kernel (benchmarks)."""
    for _ in range(count):
        mass_matrix_crba_kernel(P, q, M)
    return M[0, 0]


@njit(cache=True)
def gdahj_frames_loop(P, q, M, count):
    """``count`` GDAHJ evaluations from precomputed frames: the thesis' set-up, kinematics excluded."""
    n = q.shape[0]
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    W = np.empty((12, n))
    frames_into(P, q, R, p)
    for _ in range(count):
        gdahj_from_frames(P, R, p, M, W)
    return M[0, 0]


@njit(cache=True)
def crba_trig_loop(P, q, M, count):
    """``count`` CRBA evaluations from precomputed cos/sin: the thesis' set-up."""
    n = q.shape[0]
    cs = np.empty((n, 2))
    for i in range(n):
        cs[i, 0] = np.cos(q[i])
        cs[i, 1] = np.sin(q[i])
    C = np.empty((n, 10))
    for _ in range(count):
        crba_from_trig(P, cs, M, C)
    return M[0, 0]
