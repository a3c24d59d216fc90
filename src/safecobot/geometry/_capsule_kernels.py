"""Capsule kernels: one pair with closest points and normal, and every A capsule against every B capsule.

A capsule is its axis segment ``p -> u`` swept by a sphere of radius r; the signed distance of two
capsules is the axis-segment distance minus both radii (eq. 3.3), negative when they overlap.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._qr_kernels import WHERE_PARALLEL, qr_d2, qr_params
from ._segment_kernels import (
    ISS,
    LEN2_TINY,
    NEGATIVE_RADIUS,
    NONFINITE,
    OK,
    PX,
    PY,
    PZ,
    SHAPE,
    SS,
    SX,
    SY,
    SZ,
    TABLE_ROWS,
    closest_params,
    contact_normal,
    coords_ok,
    gap2,
    point_segment_param,
    radii_status,
    vector_ok,
)

#: Layout of the flat result buffer of ``pairwise_kernel``: the (kA, kB) distance matrix first,
#: then META_LEN numbers, then as scratch the (8, kB) segment table of set B, (ROW_ROWS, kA) of A
#: and the kB radii of B (contiguous, so the distance loop vectorises).
M_KA, M_KB, M_I, M_J, M_DIST, M_PA, M_PB, M_N = 0, 1, 2, 3, 4, 5, 8, 11
META_LEN = 16
#: Rows of the per-capsule scratch of set A (e1 (3), rho, 1/rho) after the segment table of B.
ROW_ROWS = 5


@njit(cache=True, inline="always")
def buffer_length(kA, kB):
    """Length of the flat result buffer of ``pairwise_kernel`` for kA x kB capsules."""
    return kA * kB + META_LEN + TABLE_ROWS * kB + ROW_ROWS * kA + kB


#: Layout of the 10-number result of ``capsule_pair_kernel``.
C_DIST, C_P1, C_P2, C_N = 0, 1, 4, 7


@njit(cache=True, error_model="numpy")
def segment_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz):
    """Closest-point parameters (s, t): the QR method (Alg. 3.1), ``closest_params`` where it hands over.

    After the QR answer one exact coordinate-descent step (best t for s, then best s for t) is
    taken; it never increases the distance and removes most of the rounding the QR parameters
    carry for nearly parallel pairs.
    """
    a = six * six + siy * siy + siz * siz
    e = sjx * sjx + sjy * sjy + sjz * sjz
    if a <= LEN2_TINY or e <= LEN2_TINY:
        return closest_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz)
    rho = np.sqrt(a)
    s, t, where = qr_params(yx, yy, yz, six / rho, siy / rho, siz / rho, rho, sjx, sjy, sjz, e, 1.0 / e)
    if where == WHERE_PARALLEL:
        return closest_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz)
    t = point_segment_param(yx + s * six, yy + s * siy, yz + s * siz, sjx, sjy, sjz, e)
    s = point_segment_param(t * sjx - yx, t * sjy - yy, t * sjz - yz, six, siy, siz, a)
    return s, t


@njit(cache=True, error_model="numpy")
def pair_into(p1x, p1y, p1z, s1x, s1y, s1z, r1, p2x, p2y, p2z, s2x, s2y, s2z, r2, out, o):
    """Write [signed distance, closest point on axis 1 (3), on axis 2 (3), unit normal 1 -> 2 (3)] at out[o:].

    The distance is |c2 - c1| - r1 - r2 with c1, c2 evaluated from the closest-point parameters,
    so it is accurate to rounding of the coordinates even when the axes touch.
    """
    yx = p1x - p2x
    yy = p1y - p2y
    yz = p1z - p2z
    s, t = segment_params(yx, yy, yz, s1x, s1y, s1z, s2x, s2y, s2z)
    c1x = p1x + s * s1x
    c1y = p1y + s * s1y
    c1z = p1z + s * s1z
    c2x = p2x + t * s2x
    c2y = p2y + t * s2y
    c2z = p2z + t * s2z
    vx = c2x - c1x
    vy = c2y - c1y
    vz = c2z - c1z
    scale = max(
        max(abs(p1x), abs(p1y), abs(p1z)),
        max(abs(p2x), abs(p2y), abs(p2z)),
        max(abs(s1x), abs(s1y), abs(s1z)),
        max(abs(s2x), abs(s2y), abs(s2z)),
    )
    mx = 0.5 * (s2x - s1x) - yx  # midpoint of axis 2 minus midpoint of axis 1
    my = 0.5 * (s2y - s1y) - yy
    mz = 0.5 * (s2z - s1z) - yz
    nx, ny, nz = contact_normal(vx, vy, vz, s1x, s1y, s1z, s2x, s2y, s2z, mx, my, mz, scale)
    out[o + C_DIST] = np.sqrt(vx * vx + vy * vy + vz * vz) - r1 - r2
    out[o + C_P1] = c1x
    out[o + C_P1 + 1] = c1y
    out[o + C_P1 + 2] = c1z
    out[o + C_P2] = c2x
    out[o + C_P2 + 1] = c2y
    out[o + C_P2 + 2] = c2z
    out[o + C_N] = nx
    out[o + C_N + 1] = ny
    out[o + C_N + 2] = nz


@njit(cache=True, error_model="numpy")
def capsule_pair_kernel(p1, u1, p2, u2, radii, out):
    """One capsule pair: p1, u1, p2, u2 (3,) [m], radii (2,) [m], out (10,) as in ``pair_into``."""
    points_of_3 = 0
    for v in (p1, u1, p2, u2):
        points_of_3 += v.shape[0] == 3
    if points_of_3 != 4 or radii.shape[0] != 2 or out.shape[0] < 10:
        return SHAPE
    if not (vector_ok(p1) and vector_ok(u1) and vector_ok(p2) and vector_ok(u2)):
        return NONFINITE
    if radii_status(radii) != OK:
        return radii_status(radii)
    pair_into(
        p1[0],
        p1[1],
        p1[2],
        u1[0] - p1[0],
        u1[1] - p1[1],
        u1[2] - p1[2],
        radii[0],
        p2[0],
        p2[1],
        p2[2],
        u2[0] - p2[0],
        u2[1] - p2[1],
        u2[2] - p2[2],
        radii[1],
        out,
        0,
    )
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def _pairwise_checks(PA, UA, RA, PB, UB, RB, buf):
    kA = PA.shape[0]
    kB = PB.shape[0]
    if PA.shape[1] != 3 or UA.shape[0] != kA or UA.shape[1] != 3 or RA.shape[0] != kA:
        return SHAPE
    if PB.shape[1] != 3 or UB.shape[0] != kB or UB.shape[1] != 3 or RB.shape[0] != kB:
        return SHAPE
    if kA == 0 or kB == 0 or buf.shape[0] != buffer_length(kA, kB):
        return SHAPE
    if buf[kA * kB + M_KA] != kA or buf[kA * kB + M_KB] != kB:
        return SHAPE
    if not (coords_ok(PA) and coords_ok(UA) and coords_ok(PB) and coords_ok(UB)):
        return NONFINITE
    status = radii_status(RA)
    if status != OK:
        return status
    return radii_status(RB)


@njit(cache=True, error_model="numpy")
def pairwise_kernel(PA, UA, RA, PB, UB, RB, buf):
    """Every capsule of A (kA) against every capsule of B (kB); results in the flat buffer ``buf``.

    buf[:kA*kB] receives the signed distances row by row (A index major) [m]; the meta block
    (offset kA*kB) must hold kA and kB on entry and receives the closest pair (i, j), its signed
    distance, the closest points on both axes and the unit normal from A[i] towards B[j].
    The QR method fills the matrix; the closest pair is then recomputed from its closest points
    (``pair_into``), so the reported minimum carries no cancellation error.
    """
    status = _pairwise_checks(PA, UA, RA, PB, UB, RB, buf)
    if status != OK:
        return status
    return pairwise_core(PA, UA, RA, PB, UB, RB, buf)


@njit(cache=True, error_model="numpy")
def pairwise_core(PA, UA, RA, PB, UB, RB, buf):
    """The body of ``pairwise_kernel`` for inputs that have passed its checks."""
    kA = PA.shape[0]
    kB = PB.shape[0]
    m0 = kA * kB
    t0 = m0 + META_LEN
    px = buf[t0 + PX * kB : t0 + (PX + 1) * kB]
    py = buf[t0 + PY * kB : t0 + (PY + 1) * kB]
    pz = buf[t0 + PZ * kB : t0 + (PZ + 1) * kB]
    sx = buf[t0 + SX * kB : t0 + (SX + 1) * kB]
    sy = buf[t0 + SY * kB : t0 + (SY + 1) * kB]
    sz = buf[t0 + SZ * kB : t0 + (SZ + 1) * kB]
    ss = buf[t0 + SS * kB : t0 + (SS + 1) * kB]
    iss = buf[t0 + ISS * kB : t0 + (ISS + 1) * kB]
    for j in range(kB):  # O(kB) part, hoisted out of the pair loop
        px[j] = PB[j, 0]
        py[j] = PB[j, 1]
        pz[j] = PB[j, 2]
        sx[j] = UB[j, 0] - PB[j, 0]
        sy[j] = UB[j, 1] - PB[j, 1]
        sz[j] = UB[j, 2] - PB[j, 2]
        ss[j] = sx[j] * sx[j] + sy[j] * sy[j] + sz[j] * sz[j]
        iss[j] = 1.0 / ss[j] if ss[j] > LEN2_TINY else 0.0
    # O(kA) part first, so the square roots of all rows pipeline instead of stalling each row
    e0 = t0 + TABLE_ROWS * kB
    E = buf[e0 : e0 + ROW_ROWS * kA].reshape((ROW_ROWS, kA))
    for i in range(kA):
        six = UA[i, 0] - PA[i, 0]
        siy = UA[i, 1] - PA[i, 1]
        siz = UA[i, 2] - PA[i, 2]
        a = six * six + siy * siy + siz * siz
        inv = 1.0 / np.sqrt(a) if a > LEN2_TINY else 0.0  # 0 makes every pair of row i "parallel"
        E[0, i] = six * inv
        E[1, i] = siy * inv
        E[2, i] = siz * inv
        E[3, i] = a * inv
        E[4, i] = inv
    flagged = 0
    for i in range(kA):
        ax, ay, az = PA[i, 0], PA[i, 1], PA[i, 2]
        ex, ey, ez, rho = E[0, i], E[1, i], E[2, i], E[3, i]
        o = i * kB
        if E[4, i] > 0.0:
            for j in range(kB):
                d2 = qr_d2(ax - px[j], ay - py[j], az - pz[j], ex, ey, ez, rho, sx[j], sy[j], sz[j], ss[j], iss[j])
                buf[o + j] = d2
                flagged += d2 < 0.0
        else:
            for j in range(kB):
                buf[o + j] = -1.0  # zero-length capsule of A: every pair goes the robust route
            flagged += kB
    if flagged:  # zero-length capsule of A, near-parallel or nearly touching pair: robust route
        for i in range(kA):
            ax, ay, az = PA[i, 0], PA[i, 1], PA[i, 2]
            for j in range(kB):
                if buf[i * kB + j] < 0.0:
                    yx, yy, yz = ax - px[j], ay - py[j], az - pz[j]
                    six, siy, siz = UA[i, 0] - ax, UA[i, 1] - ay, UA[i, 2] - az
                    s, t = closest_params(yx, yy, yz, six, siy, siz, sx[j], sy[j], sz[j])
                    buf[i * kB + j] = gap2(yx, yy, yz, six, siy, siz, sx[j], sy[j], sz[j], s, t)
    rb = buf[e0 + ROW_ROWS * kA : e0 + ROW_ROWS * kA + kB]
    for j in range(kB):
        rb[j] = RB[j]
    for i in range(kA):  # straight-line on contiguous rows: vectorises (sqrt included)
        ri = RA[i]
        o = i * kB
        for j in range(kB):
            buf[o + j] = np.sqrt(buf[o + j]) - ri - rb[j]
    best = np.inf
    bk = 0
    for k in range(m0):  # first minimum in row-major order
        d = buf[k]
        better = d < best
        best = d if better else best
        bk = k if better else bk
    bi = bk // kB
    bj = bk - bi * kB
    pair_into(
        PA[bi, 0],
        PA[bi, 1],
        PA[bi, 2],
        UA[bi, 0] - PA[bi, 0],
        UA[bi, 1] - PA[bi, 1],
        UA[bi, 2] - PA[bi, 2],
        RA[bi],
        px[bj],
        py[bj],
        pz[bj],
        sx[bj],
        sy[bj],
        sz[bj],
        RB[bj],
        buf,
        m0 + M_DIST,
    )
    buf[m0 + M_I] = bi
    buf[m0 + M_J] = bj
    buf[bi * kB + bj] = buf[m0 + M_DIST]
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def result_buffer_status(buf, kA, kB):
    """SHAPE unless ``buf`` is a result buffer made for kA x kB capsules (kA, kB >= 1), else OK."""
    if kA <= 0 or kB <= 0 or buf.shape[0] != buffer_length(kA, kB):
        return SHAPE
    if buf[kA * kB + M_KA] != kA or buf[kA * kB + M_KB] != kB:
        return SHAPE
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def table_status(T):
    """Checks of a capsule table T (k, 7): SHAPE, NONFINITE (incl. |x| > COORD_LIMIT), NEGATIVE_RADIUS or OK.

    One pass over the table instead of six strided ones over its columns.
    """
    if T.shape[1] != 7:
        return SHAPE
    if not coords_ok(T):
        return NONFINITE
    negative = 0
    for i in range(T.shape[0]):
        negative += T[i, 6] < 0.0
    return NEGATIVE_RADIUS if negative else OK


@njit(cache=True, error_model="numpy")
def pairwise_packed_kernel(A, B, buf):
    """``pairwise_kernel`` on packed capsule tables A (kA, 7) and B (kB, 7): start (3), end (3), radius.

    Three arguments instead of seven: Numba's per-argument type check is most of a 7 x 10 call.
    """
    kA = A.shape[0]
    kB = B.shape[0]
    status = result_buffer_status(buf, kA, kB) or table_status(A) or table_status(B)
    if status != OK:
        return status
    return pairwise_core(A[:, 0:3], A[:, 3:6], A[:, 6], B[:, 0:3], B[:, 3:6], B[:, 6], buf)


@njit(cache=True, error_model="numpy")
def pairwise_query_kernel(block):
    """The block of a ``PairwiseQuery``: [kA, kB, A (kA*7), B (kB*7), result buffer], one argument."""
    kA = int(block[0])
    kB = int(block[1])
    n_in = 2 + 7 * (kA + kB)
    if kA <= 0 or kB <= 0 or block.shape[0] < n_in:
        return SHAPE
    T = block[2:n_in].reshape((kA + kB, 7))
    buf = block[n_in:]
    status = result_buffer_status(buf, kA, kB) or table_status(T)
    if status != OK:
        return status
    return pairwise_core(T[:kA, 0:3], T[:kA, 3:6], T[:kA, 6], T[kA:, 0:3], T[kA:, 3:6], T[kA:, 6], buf)
