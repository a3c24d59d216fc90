"""Baselines: Ericson's clamped closest-point method, as published, "modified", and branch-free.

Ericson, *Real-Time Collision Detection* (2005), sec. 5.1.9 (ClosestPtSegmentSegment): solve the
2x2 normal equations for the line-line parameter s, clamp it, take t as the best parameter for that
s, and when t leaves [0, 1] clamp t and take s as the best parameter for that t.

- ``ericson``: the book's control flow, every quantity formed per pair (thesis Table 3.1, "method in [5]").
- ``ericson-modified``: the thesis' improvement of the baseline, ``S = u - p`` and ``|S|^2`` of each
  segment moved out of the O(k^2) loop (Table 3.1, "method in [5] modified").
- ``ericson-branchless`` (ours, not in the thesis): the same treatment our QR kernel gets, so the
  benchmark can tell what the method buys from what the evaluation strategy buys: 1/|S|^2 hoisted
  too, and the conditional re-clamp replaced by one unconditional step ``s = clamp((b t - c) / a)``
  (when t needed no clamping this returns Ericson's s again), which makes the loop vectorise.
"""

from __future__ import annotations

from numba import njit

from .._kernel_call import OK
from ._segment_kernels import (
    ISS,
    LEN2_TINY,
    PX,
    PY,
    PZ,
    SS,
    SX,
    SY,
    SZ,
    clamp01,
    gap2,
    square_output_table,
    upper_row,
)


@njit(cache=True, error_model="numpy")
def ericson_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, a, e):
    """Ericson's (s, t) for y = p_i - p_j, directions S_i, S_j and squared lengths a, e [m^2].

    Degenerate segments (squared length <= LEN2_TINY) are points, as with Ericson's EPSILON;
    for parallel segments (denominator 0) s = 0, which still yields the exact distance.
    """
    f = sjx * yx + sjy * yy + sjz * yz
    if a <= LEN2_TINY:
        if e <= LEN2_TINY:
            return 0.0, 0.0
        return 0.0, clamp01(f / e)
    c = six * yx + siy * yy + siz * yz
    if e <= LEN2_TINY:
        return clamp01(-c / a), 0.0
    b = six * sjx + siy * sjy + siz * sjz
    denom = a * e - b * b
    s = clamp01((b * f - c * e) / denom) if denom != 0.0 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        return clamp01(-c / a), 0.0
    if t > 1.0:
        return clamp01((b - c) / a), 1.0
    return s, t


@njit(cache=True, error_model="numpy", inline="always")
def ericson_branchless_d2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, a, e, ia, ie):
    """Ericson's squared distance without data-dependent branches; ia = 1/a and ie = 1/e (0 for points)."""
    f = sjx * yx + sjy * yy + sjz * yz
    c = six * yx + siy * yy + siz * yz
    b = six * sjx + siy * sjy + siz * sjz
    denom = a * e - b * b
    s = clamp01((b * f - c * e) / denom)
    s = s if denom > 0.0 else 0.0
    t = clamp01((b * s + f) * ie)
    s = clamp01((b * t - c) * ia)
    return gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, t)


@njit(cache=True, error_model="numpy")
def all_pairs_ericson_kernel(P, U, out):
    """out (k, k): Ericson squared distances for i < j, every quantity formed per pair; zeros elsewhere."""
    k = P.shape[0]
    status, _ = square_output_table(P, U, out)  # checks only: this variant reads P and U
    if status != OK:
        return status
    for i in range(k):
        row = upper_row(out, i)
        for j in range(i + 1, k):
            six = U[i, 0] - P[i, 0]
            siy = U[i, 1] - P[i, 1]
            siz = U[i, 2] - P[i, 2]
            sjx = U[j, 0] - P[j, 0]
            sjy = U[j, 1] - P[j, 1]
            sjz = U[j, 2] - P[j, 2]
            yx = P[i, 0] - P[j, 0]
            yy = P[i, 1] - P[j, 1]
            yz = P[i, 2] - P[j, 2]
            a = six * six + siy * siy + siz * siz
            e = sjx * sjx + sjy * sjy + sjz * sjz
            s, t = ericson_params(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, a, e)
            row[j] = gap2(yx, yy, yz, six, siy, siz, sjx, sjy, sjz, s, t)
    return OK


@njit(cache=True, error_model="numpy")
def all_pairs_ericson_modified_kernel(P, U, out):
    """out (k, k): Ericson squared distances for i < j with S and |S|^2 hoisted per segment."""
    k = P.shape[0]
    status, T = square_output_table(P, U, out)
    if status != OK:
        return status
    px, py, pz, sx, sy, sz, ss = T[PX], T[PY], T[PZ], T[SX], T[SY], T[SZ], T[SS]
    for i in range(k):
        row = upper_row(out, i)
        ax, ay, az = px[i], py[i], pz[i]
        six, siy, siz, a = sx[i], sy[i], sz[i], ss[i]
        for j in range(i + 1, k):
            yx = ax - px[j]
            yy = ay - py[j]
            yz = az - pz[j]
            s, t = ericson_params(yx, yy, yz, six, siy, siz, sx[j], sy[j], sz[j], a, ss[j])
            row[j] = gap2(yx, yy, yz, six, siy, siz, sx[j], sy[j], sz[j], s, t)
    return OK


@njit(cache=True, error_model="numpy")
def all_pairs_ericson_branchless_kernel(P, U, out):
    """out (k, k): branch-free Ericson squared distances for i < j; zeros elsewhere.

    Zero-length segments need no branch either: their 1/|S|^2 is stored as 0, which turns the
    formulas into Ericson's point cases (s = 0, or t = 0 with s = clamp(-c / a)).
    """
    k = P.shape[0]
    status, T = square_output_table(P, U, out)
    if status != OK:
        return status
    px, py, pz, sx, sy, sz, ss, iss = T[PX], T[PY], T[PZ], T[SX], T[SY], T[SZ], T[SS], T[ISS]
    for i in range(k):
        row = upper_row(out, i)
        ax, ay, az = px[i], py[i], pz[i]
        six, siy, siz, a, ia = sx[i], sy[i], sz[i], ss[i], iss[i]
        for j in range(i + 1, k):
            row[j] = ericson_branchless_d2(
                ax - px[j], ay - py[j], az - pz[j], six, siy, siz, sx[j], sy[j], sz[j], a, ss[j], ia, iss[j]
            )
    return OK
