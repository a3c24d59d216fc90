"""Scalar building blocks shared by the segment-distance kernels (Numba, plain float64 scalars).

Notation used by every kernel of this package: segment i runs from ``p_i`` along ``S_i = u_i - p_i``,
``A(s) = p_i + s S_i`` for ``s`` in [0, 1] (thesis eq. 3.1); segment j likewise with ``t`` (eq. 3.2);
``y = p_i - p_j`` and the gap vector is ``D(s, t) = A(s) - B(t) = y + s S_i - t S_j``.

Kernels return a :class:`safecobot._kernel_call.Status`: OK, NONFINITE (NaN, infinity or a
coordinate beyond :data:`COORD_LIMIT`), SHAPE (a bad or inconsistent shape) or NEGATIVE (a negative
radius); the Python wrappers turn it into a typed error with ``_kernel_call.raise_for_status``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import NEGATIVE, NONFINITE, OK, SHAPE

# internal API for other packages' kernels (control compiles these in)
__all__ = ["COORD_LIMIT", "closest_params"]

#: Largest accepted coordinate magnitude [m]. Far beyond any cell, and small enough that the
#: fourth powers formed inside the kernels (|S|^2 |y|^2 ~ 1e200) never overflow.
COORD_LIMIT = 1e50

#: A segment whose squared length is at or below this [m^2] is treated as a point (length 1e-100 m).
LEN2_TINY = 1e-200

#: QR fast path only while sin^2 of the angle between the segments exceeds this; below it (angles
#: under ~1e-3 rad, parallel and zero-length segments included) the pair goes to ``closest_params``.
#: The QR formulas divide by r2^2 = |S_j|^2 sin^2(angle), whose rounding error grows as
#: eps / sin^2, so the cut keeps that error under ~1e-10 relative.
PARALLEL_SIN2 = 1e-6

#: Squared norm of S_i x S_j under which the interior (line-line) candidate is skipped.
CROSS2_TINY = 1e-280


@njit(cache=True, error_model="numpy")
def clamp01(x):
    """x clamped to [0, 1] (min/max compile to branch-free instructions)."""
    return min(max(x, 0.0), 1.0)


@njit(cache=True, error_model="numpy")
def gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, t):
    """|y + s S_i - t S_j|^2, the squared distance between A(s) and B(t), evaluated directly."""
    dx = yx + s * six - t * sjx
    dy = yy + s * siy - t * sjy
    dz = yz + s * siz - t * sjz
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, error_model="numpy")
def point_segment_param(yx, yy, yz, sjx, sjy, sjz, e):
    """Parameter t in [0, 1] of the point of segment j nearest to p_j + y (e = |S_j|^2 > 0)."""
    return clamp01((yx * sjx + yy * sjy + yz * sjz) / e)


@njit(cache=True, error_model="numpy")
def closest_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz):
    """Closest-point parameters (s, t) of two segments, valid for every configuration.

    The minimum of the convex quadratic |D(s, t)|^2 over the unit square lies either at its
    interior critical point or on one of the four edges, where it is the clamped projection of
    that edge's end point. All five candidates are evaluated as real point distances and the
    smallest wins (the first one on exact ties, in the order: s = 0, s = 1, t = 0, t = 1,
    interior). This is the robust route used for near-parallel, parallel and zero-length
    segments and for reporting closest points; it costs about five point-segment distances.

    Returns
    -------
    s, t : float
        Parameters in [0, 1] of the closest points A(s) on segment i and B(t) on segment j.
    """
    a = six * six + siy * siy + siz * siz
    e = sjx * sjx + sjy * sjy + sjz * sjz
    if a <= LEN2_TINY:
        if e <= LEN2_TINY:
            return 0.0, 0.0
        return 0.0, point_segment_param(yx, yy, yz, sjx, sjy, sjz, e)
    if e <= LEN2_TINY:
        return point_segment_param(-yx, -yy, -yz, six, siy, siz, a), 0.0
    b = six * sjx + siy * sjy + siz * sjz
    c = six * yx + siy * yy + siz * yz
    f = sjx * yx + sjy * yy + sjz * yz
    # edge s = 0: B(t) nearest to p_i
    bs, bt = 0.0, clamp01(f / e)
    best = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, bs, bt)
    # edge s = 1: nearest to u_i
    t = clamp01((f + b) / e)
    g = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, 1.0, t)
    if g < best:
        best, bs, bt = g, 1.0, t
    # edge t = 0: A(s) nearest to p_j
    s = clamp01(-c / a)
    g = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, 0.0)
    if g < best:
        best, bs, bt = g, s, 0.0
    # edge t = 1: nearest to u_j
    s = clamp01((b - c) / a)
    g = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, 1.0)
    if g < best:
        best, bs, bt = g, s, 1.0
    # interior critical point; Lagrange's identity turns the normal-equation numerators
    # b f - c e and a f - b c into dot products with n = S_i x S_j, which lose less to
    # cancellation when the segments are nearly parallel
    nx = siy * sjz - siz * sjy
    ny = siz * sjx - six * sjz
    nz = six * sjy - siy * sjx
    nn = nx * nx + ny * ny + nz * nz
    if nn > CROSS2_TINY:
        # s = -n.(y x S_j) / nn,  t = n.(S_i x y) / nn
        s = -(nx * (yy * sjz - yz * sjy) + ny * (yz * sjx - yx * sjz) + nz * (yx * sjy - yy * sjx)) / nn
        t = (nx * (siy * yz - siz * yy) + ny * (siz * yx - six * yz) + nz * (six * yy - siy * yx)) / nn
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            # re-project B onto A(s): one exact coordinate-descent step, it never increases the gap
            t = point_segment_param(yx + s * six, yy + s * siy, yz + s * siz, sjx, sjy, sjz, e)
            g = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, t)
            if g < best:
                bs, bt = s, t
    return bs, bt


@njit(cache=True, error_model="numpy")
def scale_free_unit(x, y, z):
    """(x, y, z) / |(x, y, z)| computed without under- or overflow; (0, 0, 0) stays (0, 0, 0)."""
    m = max(abs(x), abs(y), abs(z))
    if m == 0.0:
        return 0.0, 0.0, 0.0
    x, y, z = x / m, y / m, z / m
    inv = 1.0 / np.sqrt(x * x + y * y + z * z)
    return x * inv, y * inv, z * inv


@njit(cache=True, error_model="numpy")
def contact_normal(vx, vy, vz, six, siy, siz, sjx, sjy, sjz, mx, my, mz, scale):
    """Unit normal pointing from axis i towards axis j.

    ``v = B(t) - A(s)`` is the closest-point difference, ``m`` the vector from the midpoint of
    axis i to the midpoint of axis j, ``scale`` the size of the input coordinates. When |v| is
    above rounding level (64 eps * scale) the normal is v / |v|. Otherwise (touching or crossing
    axes) the rule is, in order: the common perpendicular S_i x S_j of non-parallel axes, turned
    to make a non-negative angle with m; the direction of m; a unit vector perpendicular to the
    longer axis (its cross product with the coordinate axis of its smallest component); finally
    +z when both axes are the same point. The result is always a unit vector.
    """
    tiny = 64.0 * 2.220446049250313e-16 * scale
    if max(abs(vx), abs(vy), abs(vz)) > tiny:
        return scale_free_unit(vx, vy, vz)
    nx = siy * sjz - siz * sjy
    ny = siz * sjx - six * sjz
    nz = six * sjy - siy * sjx
    a = six * six + siy * siy + siz * siz
    e = sjx * sjx + sjy * sjy + sjz * sjz
    if nx * nx + ny * ny + nz * nz > PARALLEL_SIN2 * a * e and a * e > 0.0:
        ux, uy, uz = scale_free_unit(nx, ny, nz)
        if ux * mx + uy * my + uz * mz < 0.0:
            return -ux, -uy, -uz
        return ux, uy, uz
    if max(abs(mx), abs(my), abs(mz)) > tiny:
        return scale_free_unit(mx, my, mz)
    if e > a:
        six, siy, siz = sjx, sjy, sjz
    if six == 0.0 and siy == 0.0 and siz == 0.0:
        return 0.0, 0.0, 1.0
    ax, ay, az = abs(six), abs(siy), abs(siz)
    # S x e_k for the coordinate axis k where S is smallest: never parallel to S
    if ax <= ay and ax <= az:
        return scale_free_unit(0.0, siz, -siy)
    if ay <= az:
        return scale_free_unit(-siz, 0.0, six)
    return scale_free_unit(siy, -six, 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def coords_ok(x):
    """True when every entry of the 2-D array x is finite and |x| <= COORD_LIMIT.

    Accumulates instead of returning early (branch-free, ~2x faster on hot-path inputs):
    ``v - v`` is NaN exactly for NaN and infinity, and NaN survives the sum.
    """
    acc = 0.0
    m = 0.0
    for i in range(x.shape[0]):
        for k in range(x.shape[1]):
            v = x[i, k]
            acc += v - v
            m = max(m, abs(v))
    return acc == 0.0 and m <= COORD_LIMIT


@njit(cache=True, error_model="numpy", inline="always")
def vector_ok(x):
    """``coords_ok`` for a 1-D array."""
    acc = 0.0
    m = 0.0
    for i in range(x.shape[0]):
        v = x[i]
        acc += v - v
        m = max(m, abs(v))
    return acc == 0.0 and m <= COORD_LIMIT


@njit(cache=True, error_model="numpy", inline="always")
def radii_status(r):
    """OK, NONFINITE (NaN, inf or above COORD_LIMIT) or NEGATIVE for the 1-D radii r."""
    if not vector_ok(r):
        return NONFINITE
    negative = 0
    for i in range(r.shape[0]):
        negative += r[i] < 0.0
    return NEGATIVE if negative else OK


#: Rows of the segment table built by ``pack_segments`` (structure of arrays, one column per
#: segment, so the pair loops read consecutive memory and vectorise).
PX, PY, PZ, SX, SY, SZ, SS, ISS = range(8)
TABLE_ROWS = 8


@njit(cache=True, error_model="numpy")
def pack_segments(P, U, T):
    """Fill T (8, k) with the per-segment O(k) data p, S = u - p, |S|^2 and 1 / |S|^2.

    1 / |S|^2 is stored as 0 for a zero-length segment (|S|^2 <= LEN2_TINY), which makes every
    pair with it fail the QR parallel test and take the robust route. Returns OK, NONFINITE or SHAPE.
    """
    k = P.shape[0]
    if P.shape[1] != 3 or U.shape[0] != k or U.shape[1] != 3 or T.shape[0] != TABLE_ROWS or T.shape[1] != k:
        return SHAPE
    if not (coords_ok(P) and coords_ok(U)):
        return NONFINITE
    for i in range(k):
        sx = U[i, 0] - P[i, 0]
        sy = U[i, 1] - P[i, 1]
        sz = U[i, 2] - P[i, 2]
        ss = sx * sx + sy * sy + sz * sz
        T[PX, i] = P[i, 0]
        T[PY, i] = P[i, 1]
        T[PZ, i] = P[i, 2]
        T[SX, i] = sx
        T[SY, i] = sy
        T[SZ, i] = sz
        T[SS, i] = ss
        T[ISS, i] = 1.0 / ss if ss > LEN2_TINY else 0.0
    return OK


@njit(cache=True, error_model="numpy")
def square_output_table(P, U, out):
    """(status, T) for an all-pairs kernel: out must be (k, k); T (8, k) is the packed segment table."""
    k = P.shape[0]
    T = np.empty((TABLE_ROWS, k))
    if out.shape[0] != k or out.shape[1] != k:
        return SHAPE, T
    return pack_segments(P, U, T), T


@njit(cache=True, error_model="numpy", inline="always")
def upper_row(out, i):
    """Row i of an all-pairs result with its entries j <= i set to 0 (only j > i are distances)."""
    row = out[i]
    for j in range(i + 1):
        row[j] = 0.0
    return row


@njit(cache=True, error_model="numpy")
def robust_pair_d2(T, i, j):
    """Squared distance of segments i and j of the table T through ``closest_params``."""
    yx = T[PX, i] - T[PX, j]
    yy = T[PY, i] - T[PY, j]
    yz = T[PZ, i] - T[PZ, j]
    six, siy, siz = T[SX, i], T[SY, i], T[SZ, i]
    sjx, sjy, sjz = T[SX, j], T[SY, j], T[SZ, j]
    s, t = closest_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz)
    return gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, t)
