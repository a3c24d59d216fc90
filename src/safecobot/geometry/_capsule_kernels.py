"""Capsule kernels: one pair with closest points and normal, and every A capsule against every B capsule.

A capsule is its axis segment ``p -> u`` swept by a sphere of radius r; the signed distance of two
capsules is the axis-segment distance minus both radii (eq. 3.3), negative when they overlap.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import NEGATIVE, NONFINITE, OK, SHAPE
from ._qr_kernels import WHERE_PARALLEL, qr_d2, qr_params
from ._segment_kernels import (
    COORD_LIMIT,
    ISS,
    LEN2_TINY,
    PX,
    PY,
    PZ,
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
    vector_ok,
)

# internal API for other packages' kernels (control compiles these in)
__all__ = ["M_DIST", "M_I", "M_J", "M_N", "M_PA", "M_PB", "buffer_length", "pairwise_core", "table_status"]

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
def capsule_pair_kernel(p1, u1, r1, p2, u2, r2, out):
    """One capsule pair: axes p1 -> u1 and p2 -> u2 (3,) [m], radii r1, r2 [m], out (10,) as in ``pair_into``.

    Returns SHAPE (a point not of length 3, out shorter than 10), NONFINITE (NaN, infinity or a
    magnitude above COORD_LIMIT), NEGATIVE (a negative radius) or OK.
    """
    if p1.shape[0] != 3 or u1.shape[0] != 3 or p2.shape[0] != 3 or u2.shape[0] != 3 or out.shape[0] < 10:
        return SHAPE
    radii_ok = (r1 - r1) + (r2 - r2) == 0.0 and max(abs(r1), abs(r2)) <= COORD_LIMIT
    if not (vector_ok(p1) and vector_ok(u1) and vector_ok(p2) and vector_ok(u2) and radii_ok):
        return NONFINITE
    if r1 < 0.0 or r2 < 0.0:
        return NEGATIVE
    pair_into(
        p1[0],
        p1[1],
        p1[2],
        u1[0] - p1[0],
        u1[1] - p1[1],
        u1[2] - p1[2],
        r1,
        p2[0],
        p2[1],
        p2[2],
        u2[0] - p2[0],
        u2[1] - p2[1],
        u2[2] - p2[2],
        r2,
        out,
        0,
    )
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def result_buffer_status(buf, kA, kB):
    """SHAPE unless ``buf`` is a result buffer made for kA x kB capsules (kA, kB >= 1), else OK.

    The meta block of a buffer names the sizes it was made for (``PairwiseResult`` writes them,
    ``pairwise_new_kernel`` for a new buffer), so a result of another shape is never overwritten.
    """
    if kA <= 0 or kB <= 0 or buf.shape[0] != buffer_length(kA, kB):
        return SHAPE
    if buf[kA * kB + M_KA] != kA or buf[kA * kB + M_KB] != kB:
        return SHAPE
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def input_status(acc, big, negative):
    """Status of the accumulated input checks: NONFINITE (NaN/inf: ``acc`` is NaN; a magnitude above
    COORD_LIMIT: ``big``), else NEGATIVE for a negative radius, else OK."""
    if not (acc == 0.0 and big <= COORD_LIMIT):
        return NONFINITE
    return NEGATIVE if negative else OK


@njit(cache=True, error_model="numpy", inline="always")
def capsule_checks(p0, p1, p2, u0, u1, u2, r):
    """The input checks of one capsule (start, end, radius): ``(v - v summed, largest magnitude, r < 0)``.

    The sum is NaN exactly when some value is NaN or infinite; callers accumulate the three over a set.
    """
    acc = (p0 - p0) + (p1 - p1) + (p2 - p2) + (u0 - u0) + (u1 - u1) + (u2 - u2) + (r - r)
    big = max(max(max(abs(p0), abs(p1)), max(abs(p2), abs(r))), max(abs(u0), max(abs(u1), abs(u2))))
    return acc, big, r < 0.0


@njit(cache=True, error_model="numpy", inline="always")
def fill_b_table(PB, UB, RB, buf, kA):
    """Per-capsule data of set B into the scratch of ``buf``: the (8, kB) segment table and the radii.

    Returns ``(acc, big, negative)`` over the inputs read: ``acc`` sums ``v - v`` (NaN exactly when
    some v is NaN or infinite), ``big`` is the largest magnitude, ``negative`` counts radii < 0.
    One pass does the checks and the O(kB) work; the divisions are unconditional (branch-free).
    """
    kB = PB.shape[0]
    t0 = kA * kB + META_LEN
    rb0 = t0 + TABLE_ROWS * kB + ROW_ROWS * kA
    acc = 0.0
    big = 0.0
    negative = 0
    for j in range(kB):
        p0 = PB[j, 0]
        p1 = PB[j, 1]
        p2 = PB[j, 2]
        u0 = UB[j, 0]
        u1 = UB[j, 1]
        u2 = UB[j, 2]
        r = RB[j]
        a, b, neg = capsule_checks(p0, p1, p2, u0, u1, u2, r)
        acc += a
        big = max(big, b)
        negative += neg
        sx = u0 - p0
        sy = u1 - p1
        sz = u2 - p2
        ss = sx * sx + sy * sy + sz * sz
        inv = 1.0 / max(ss, LEN2_TINY)
        buf[t0 + PX * kB + j] = p0
        buf[t0 + PY * kB + j] = p1
        buf[t0 + PZ * kB + j] = p2
        buf[t0 + SX * kB + j] = sx
        buf[t0 + SY * kB + j] = sy
        buf[t0 + SZ * kB + j] = sz
        buf[t0 + SS * kB + j] = ss
        buf[t0 + ISS * kB + j] = inv if ss > LEN2_TINY else 0.0
        buf[rb0 + j] = r
    return acc, big, negative


@njit(cache=True, error_model="numpy", inline="always")
def fill_a_rows(PA, UA, RA, buf, kB):
    """Per-capsule data of set A into the scratch of ``buf``: e1 = S / |S| (3), rho = |S| and 1 / rho
    (0 for a zero-length axis); returns the checks of its inputs like :func:`fill_b_table`."""
    kA = PA.shape[0]
    e0 = kA * kB + META_LEN + TABLE_ROWS * kB
    acc = 0.0
    big = 0.0
    negative = 0
    for i in range(kA):
        p0 = PA[i, 0]
        p1 = PA[i, 1]
        p2 = PA[i, 2]
        u0 = UA[i, 0]
        u1 = UA[i, 1]
        u2 = UA[i, 2]
        r = RA[i]
        a, b, neg = capsule_checks(p0, p1, p2, u0, u1, u2, r)
        acc += a
        big = max(big, b)
        negative += neg
        six = u0 - p0
        siy = u1 - p1
        siz = u2 - p2
        a = six * six + siy * siy + siz * siz
        inv = 1.0 / np.sqrt(max(a, LEN2_TINY))
        inv = inv if a > LEN2_TINY else 0.0  # 0 makes every pair of row i "parallel"
        buf[e0 + i] = six * inv
        buf[e0 + kA + i] = siy * inv
        buf[e0 + 2 * kA + i] = siz * inv
        buf[e0 + 3 * kA + i] = a * inv
        buf[e0 + 4 * kA + i] = inv
    return acc, big, negative


@njit(cache=True, error_model="numpy")
def pairwise_kernel(PA, UA, RA, PB, UB, RB, buf):
    """Every capsule of A (kA) against every capsule of B (kB); results in the flat buffer ``buf``.

    buf[:kA*kB] receives the signed distances row by row (A index major) [m]; the meta block
    (offset kA*kB) receives the closest pair (i, j), its signed distance, the closest points on both
    axes and the unit normal from A[i] towards B[j] (see :func:`result_buffer_status` for the sizes
    it holds). The QR method fills the matrix; the closest pair is then recomputed from its closest
    points (``pair_into``), so the reported minimum carries no cancellation error.
    Returns SHAPE, NONFINITE, NEGATIVE or OK (only then are the results written).
    """
    kA = PA.shape[0]
    kB = PB.shape[0]
    if PA.shape[1] != 3 or UA.shape[0] != kA or UA.shape[1] != 3 or RA.shape[0] != kA:
        return SHAPE
    if PB.shape[1] != 3 or UB.shape[0] != kB or UB.shape[1] != 3 or RB.shape[0] != kB:
        return SHAPE
    status = result_buffer_status(buf, kA, kB)
    if status != OK:
        return status
    acc_b, big_b, neg_b = fill_b_table(PB, UB, RB, buf, kA)
    acc_a, big_a, neg_a = fill_a_rows(PA, UA, RA, buf, kB)
    status = input_status(acc_a + acc_b, max(big_a, big_b), neg_a + neg_b)
    if status != OK:
        return status
    return pairwise_from_tables(PA, UA, RA, RB, buf)


@njit(cache=True, error_model="numpy")
def pairwise_new_kernel(PA, UA, RA, PB, UB, RB, buf):
    """``pairwise_kernel`` into a new, uninitialised buffer of the right length: its sizes are written first."""
    kA = PA.shape[0]
    kB = PB.shape[0]
    if kA <= 0 or kB <= 0 or buf.shape[0] != buffer_length(kA, kB):
        return SHAPE
    buf[kA * kB + M_KA] = kA
    buf[kA * kB + M_KB] = kB
    return pairwise_kernel(PA, UA, RA, PB, UB, RB, buf)


@njit(cache=True, error_model="numpy")
def pairwise_core(PA, UA, RA, PB, UB, RB, buf):
    """The body of ``pairwise_kernel`` for inputs that have passed its checks (no status, no meta sizes)."""
    fill_b_table(PB, UB, RB, buf, PA.shape[0])
    fill_a_rows(PA, UA, RA, buf, PB.shape[0])
    return pairwise_from_tables(PA, UA, RA, RB, buf)


@njit(cache=True, error_model="numpy", fastmath={"nnan", "ninf", "nsz"})
def _finite_min(x, m):
    """min(x[:m]) of finite values, m >= 1 (the flags let the reduction vectorise; a minimum involves
    no rounding, so the result is exact)."""
    best = x[0]
    for k in range(1, m):
        best = min(best, x[k])
    return best


@njit(cache=True, error_model="numpy")
def first_minimum(x, m):
    """Index of the first minimum of x[:m], finite values, m >= 1 (row-major ties: the first wins)."""
    best = _finite_min(x, m)
    for k in range(m):
        if x[k] == best:
            return k
    return 0


@njit(cache=True, error_model="numpy")
def pairwise_from_tables(PA, UA, RA, RB, buf):
    """Distance matrix, closest pair and its geometry from the tables of ``fill_b_table`` and ``fill_a_rows``.

    The tables are read at their offsets in ``buf`` rather than through views: every view of an
    array costs the kernel a reference count on its memory.
    """
    kA = PA.shape[0]
    kB = RB.shape[0]
    m0 = kA * kB
    t0 = m0 + META_LEN
    o_px = t0 + PX * kB
    o_py = t0 + PY * kB
    o_pz = t0 + PZ * kB
    o_sx = t0 + SX * kB
    o_sy = t0 + SY * kB
    o_sz = t0 + SZ * kB
    o_ss = t0 + SS * kB
    o_iss = t0 + ISS * kB
    e0 = t0 + TABLE_ROWS * kB
    o_rb = e0 + ROW_ROWS * kA  # radii of B
    flagged = 0
    for i in range(kA):
        ax, ay, az = PA[i, 0], PA[i, 1], PA[i, 2]
        ex, ey, ez, rho = buf[e0 + 0 * kA + i], buf[e0 + 1 * kA + i], buf[e0 + 2 * kA + i], buf[e0 + 3 * kA + i]
        ri = RA[i]
        o = i * kB
        if buf[e0 + 4 * kA + i] > 0.0:
            for j in range(kB):  # straight-line code: vectorises (sqrt included)
                d2 = qr_d2(
                    ax - buf[o_px + j],
                    ay - buf[o_py + j],
                    az - buf[o_pz + j],
                    ex,
                    ey,
                    ez,
                    rho,
                    buf[o_sx + j],
                    buf[o_sy + j],
                    buf[o_sz + j],
                    buf[o_ss + j],
                    buf[o_iss + j],
                )
                buf[o + j] = np.sqrt(d2) - ri - buf[o_rb + j]  # NaN where qr_d2 hands the pair over (d2 = -1)
                flagged += d2 < 0.0
        else:
            for j in range(kB):
                buf[o + j] = np.nan  # zero-length capsule of A: every pair goes the robust route
            flagged += kB
    if flagged:  # zero-length capsule of A, near-parallel or nearly touching pair: robust route
        for i in range(kA):
            ax, ay, az = PA[i, 0], PA[i, 1], PA[i, 2]
            for j in range(kB):
                if buf[i * kB + j] != buf[i * kB + j]:
                    yx, yy, yz = ax - buf[o_px + j], ay - buf[o_py + j], az - buf[o_pz + j]
                    six, siy, siz = UA[i, 0] - ax, UA[i, 1] - ay, UA[i, 2] - az
                    s, t = closest_params(yx, yy, yz, six, siy, siz, buf[o_sx + j], buf[o_sy + j], buf[o_sz + j])
                    d2 = gap2(yx, yy, yz, six, siy, siz, buf[o_sx + j], buf[o_sy + j], buf[o_sz + j], s, t)
                    buf[i * kB + j] = np.sqrt(d2) - RA[i] - buf[o_rb + j]
    bk = first_minimum(buf, m0)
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
        buf[o_px + bj],
        buf[o_py + bj],
        buf[o_pz + bj],
        buf[o_sx + bj],
        buf[o_sy + bj],
        buf[o_sz + bj],
        buf[o_rb + bj],
        buf,
        m0 + M_DIST,
    )
    buf[m0 + M_I] = bi
    buf[m0 + M_J] = bj
    buf[bi * kB + bj] = buf[m0 + M_DIST]
    return OK


@njit(cache=True, error_model="numpy", inline="always")
def table_status(T):
    """Checks of a capsule table T (k, 7): SHAPE, NONFINITE (incl. |x| > COORD_LIMIT), NEGATIVE or OK.

    One pass over the table instead of six strided ones over its columns.
    """
    if T.shape[1] != 7:
        return SHAPE
    if not coords_ok(T):
        return NONFINITE
    negative = 0
    for i in range(T.shape[0]):
        negative += T[i, 6] < 0.0
    return NEGATIVE if negative else OK


@njit(cache=True, error_model="numpy")
def pairwise_packed_kernel(A, B, buf):
    """``pairwise_kernel`` on packed capsule tables A (kA, 7) and B (kB, 7): start (3), end (3), radius.

    Three arguments instead of seven: each array argument costs a call from Python about 0.1 µs
    (its type test and unboxing).
    """
    if A.shape[1] != 7 or B.shape[1] != 7:
        return SHAPE
    return pairwise_kernel(A[:, 0:3], A[:, 3:6], A[:, 6], B[:, 0:3], B[:, 3:6], B[:, 6], buf)


@njit(cache=True, error_model="numpy")
def pairwise_packed_new_kernel(A, B, buf):
    """``pairwise_packed_kernel`` into a new, uninitialised buffer of the right length."""
    if A.shape[1] != 7 or B.shape[1] != 7:
        return SHAPE
    return pairwise_new_kernel(A[:, 0:3], A[:, 3:6], A[:, 6], B[:, 0:3], B[:, 3:6], B[:, 6], buf)


@njit(cache=True, error_model="numpy")
def pairwise_query_kernel(block):
    """The block of a ``PairwiseQuery``: [kA, kB, A (kA*7), B (kB*7), result buffer], one argument."""
    kA = int(block[0])
    kB = int(block[1])
    n_in = 2 + 7 * (kA + kB)
    if kA <= 0 or kB <= 0 or block.shape[0] < n_in:
        return SHAPE
    T = block[2:n_in].reshape((kA + kB, 7))
    return pairwise_kernel(T[:kA, 0:3], T[:kA, 3:6], T[:kA, 6], T[kA:, 0:3], T[kA:, 3:6], T[kA:, 6], block[n_in:])


@njit(cache=True, error_model="numpy")
def signed_distances_kernel(D, R):
    """D (k, k) of squared axis distances (strict upper triangle) -> signed capsule distances, in place.

    ``D[i, j] = sqrt(D[i, j]) - R[i] - R[j]`` for i < j [m] (eq. 3.3), 0 on and below the diagonal.
    Returns SHAPE (R not of length k), NONFINITE (a radius NaN, infinite or above COORD_LIMIT),
    NEGATIVE (a radius < 0) or OK; D is untouched unless OK.
    """
    k = D.shape[0]
    if D.shape[1] != k or R.shape[0] != k:
        return SHAPE
    if not vector_ok(R):
        return NONFINITE
    negative = 0
    for i in range(k):
        negative += R[i] < 0.0
    if negative:
        return NEGATIVE
    for i in range(k):
        row = D[i]
        ri = R[i]
        for j in range(i + 1):
            row[j] = 0.0
        for j in range(i + 1, k):
            row[j] = np.sqrt(row[j]) - ri - R[j]
    return OK
