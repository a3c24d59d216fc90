"""QR method for the squared distance between line segments (thesis sec. 3.1.2, Alg. 3.1).

The thin QR factorisation ``[S_i S_j] = [e1 e2] [[rho, r1], [0, r2]]`` maps the unit square of
(s, t) onto a parallelogram in the plane (e1, -e2) (eqs. 3.6-3.8), and ``|D(s, t)|^2`` is the squared
distance of the image point from the origin plus a constant out-of-plane part (eq. 3.9). With
``x00 = e1 . y`` and ``w0 = r2 * Y0 = r1 x00 - S_j . y`` (the height of edge t = 0 times r2, so the
second QR column e2 is never formed) the vertices are

==========  ====================  ================================
(s, t)      X                     r2 * Y
==========  ====================  ================================
(0, 0)      x00                   w0
(1, 0)      x10 = x00 + rho       w0
(0, 1)      x01 = x00 - r1        w1 = w0 + r2^2
(1, 1)      x11 = x01 + rho       w1
==========  ====================  ================================

Edges t = 0 and t = 1 are horizontal (segment i seen from p_j and u_j), edges s = 0 and s = 1 are
the "obliques" (segment j seen from p_i and u_i). Every per-segment quantity (S, |S|^2, 1/|S|^2
and, once per row i, rho and e1) is computed outside the O(k^2) pair loop.

Evaluation strategy (ours). The author's code walks a chain of data-dependent branches (A: foot on
edge t = 0; B: on edge t = 1; C: origin inside; D/E: the nearer oblique, its foot or a vertex),
which on random data mispredicts two to three times per pair: 30 ns per pair here, no faster
than Ericson. We evaluate Alg. 3.1 literally instead, branch-free: u_min = 0 when the origin is
inside the parallelogram, otherwise the nearest of the candidate points on edge t = 0, edge
t = 1 and the nearer oblique (the farther oblique can only win at a vertex it shares with a
horizontal edge). Each candidate is kept as ``X^2 + Y^2 - Y0^2``, which needs no division because
``Y(t)^2 - Y0^2 = t (2 w0 + t r2^2)``; the only division left is the line-line term
``Y0^2 = w0^2 / r2^2`` of the inside case. The loop then compiles to straight-line SIMD code.

Degenerate cases the published code got wrong: pairs with ``sin^2(angle) <= PARALLEL_SIN2``
(parallel, near-parallel, zero-length j) return a sentinel and are resolved by the robust
``closest_params``; a zero-length segment i is a point-segment row; all tests are closed
(segments that touch an edge line exactly are not sent to the wrong edge) and results are
clamped at 0 (rounding can make ``perp - Y0^2`` slightly negative). Nearly touching pairs, whose
difference-of-squares result has lost most of its digits, take the robust route too (about
0.1 % of random pairs), so the squared distances keep ~1e-9 relative accuracy.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernel_call import OK, SHAPE
from ._segment_kernels import (
    ISS,
    LEN2_TINY,
    PARALLEL_SIN2,
    PX,
    PY,
    PZ,
    SS,
    SX,
    SY,
    SZ,
    TABLE_ROWS,
    clamp01,
    gap2,
    pack_segments,
    point_segment_param,
    robust_pair_d2,
    square_output_table,
    upper_row,
)

# internal API for other packages' kernels and the capsules benchmark (apps.bench)
__all__ = ["WHERE_NAMES", "qr_where_histogram"]

#: Where the closest point of the parallelogram lies, as reported by ``qr_params``. The letters
#: follow the branches of the thesis author's reference code; "vertex" gathers D1, D2, E1, E2.
#: Results of ``qr_d2`` below this fraction of the pair's squared size are recomputed robustly.
CANCELLATION = 1e-6

(WHERE_A, WHERE_B, WHERE_C, WHERE_D3, WHERE_E3, WHERE_VERTEX, WHERE_PARALLEL, WHERE_POINT) = range(8)
WHERE_NAMES = ("A", "B", "C", "D3", "E3", "vertex", "parallel", "point")


@njit(cache=True, error_model="numpy", inline="always")
def qr_core(yx, yy, yz, ex, ey, ez, rho, sx, sy, sz, ss, iss):
    """Parallelogram of one pair and its candidate nearest points (Alg. 3.1, lines 1-14).

    Parameters
    ----------
    yx, yy, yz : float
        y = p_i - p_j [m].
    ex, ey, ez, rho : float
        First QR column e1 = S_i / rho and R[0, 0] = rho = |S_i| > 0 [m].
    sx, sy, sz, ss, iss : float
        S_j [m], |S_j|^2 [m^2] and 1 / |S_j|^2 (0 for a zero-length j).

    Returns
    -------
    tuple
        ``(yty, perp, r2sq, x00, x01, r1, w0, h, near0, xs, xb, xt, tob, bottom, top, oblique, inside)``:
        yty = |y|^2 and perp = |y|^2 - x00^2 [m^2]; r2sq = R[1, 1]^2; h = -r2^2 * (X where the line of edge s = 0
        crosses Y = 0); near0 tells whether that line is nearer the origin than the one of s = 1,
        xs is the X of the nearer oblique at t = 0; xb, xt and tob locate the nearest points of
        edges t = 0, t = 1 and of the nearer oblique; bottom, top and oblique are their
        ``X^2 + Y^2 - Y0^2``; inside says the origin lies in the closed parallelogram.
    """
    r1 = ex * sx + ey * sy + ez * sz  # R[0, 1]
    x00 = ex * yx + ey * yy + ez * yz
    w0 = x00 * r1 - (sx * yx + sy * yy + sz * yz)
    yty = yx * yx + yy * yy + yz * yz
    perp = yty - x00 * x00  # squared distance of p_j from line i
    r2sq = ss - r1 * r1  # R[1, 1]^2
    x10 = x00 + rho
    x01 = x00 - r1
    x11 = x01 + rho
    w1 = w0 + r2sq
    xb = max(x00, min(0.0, x10))  # X of the point of edge t = 0 nearest the origin
    xt = max(x01, min(0.0, x11))  # ... of edge t = 1
    h = -(w0 * r1 + x00 * r2sq)
    hr = rho * r2sq
    near0 = h < 0.5 * hr
    xs = x00 if near0 else x10
    tob = clamp01((r1 * xs - w0) * iss)  # foot of the origin on the nearer oblique
    bottom = xb * xb
    top = xt * xt + w0 + w1  # Y1^2 - Y0^2 = 2 w0 + r2^2
    oblique = (xs - tob * r1) * (xs - tob * r1) + tob * (w0 + w0 + tob * r2sq)
    inside = (w0 <= 0.0) & (w1 >= 0.0) & (h >= 0.0) & (h <= hr)
    return yty, perp, r2sq, x00, x01, r1, w0, h, near0, xs, xb, xt, tob, bottom, top, oblique, inside


@njit(cache=True, error_model="numpy", inline="always")
def qr_d2(yx, yy, yz, ex, ey, ez, rho, sx, sy, sz, ss, iss):
    """Squared segment distance by the QR method (eq. 3.9 without the radii) [m^2].

    Same arguments as ``qr_core``. Returns -1 when the caller must resolve the pair with
    ``closest_params`` instead: near-parallel pairs (sin^2 of the angle at most PARALLEL_SIN2, or a
    zero-length j), and pairs whose result is below CANCELLATION times the squared size of the
    pair. Eq. 3.9 forms d^2 as a difference of squares of that size, so such a result would have
    lost more than six of its digits (the thesis' eq. 3.10 errors come from these pairs).
    Branch-free, so a loop over j vectorises.
    """
    (yty, perp, r2sq, _, _, _, w0, _, _, _, _, _, _, bottom, top, oblique, inside) = qr_core(
        yx, yy, yz, ex, ey, ez, rho, sx, sy, sz, ss, iss
    )
    m = min(min(bottom, top), oblique)
    m = -(w0 * w0) / r2sq if inside else m  # u_min = 0: only the out-of-plane part is left
    d2 = max(perp + m, 0.0)
    handover = (r2sq * iss <= PARALLEL_SIN2) | (d2 < CANCELLATION * (yty + rho * rho + ss))
    return -1.0 if handover else d2


@njit(cache=True, error_model="numpy")
def qr_params(yx, yy, yz, ex, ey, ez, rho, sx, sy, sz, ss, iss):
    """Closest-point parameters (s, t) of one pair by the QR method, and where the point lies.

    Same arguments as ``qr_core``. Returns ``(s, t, where)`` with ``where`` a WHERE_* code;
    ``where == WHERE_PARALLEL`` means the pair is near-parallel and s, t are meaningless.
    On ties the candidates win in the order: inside, edge t = 0, edge t = 1, oblique.
    """
    (_, _, r2sq, x00, x01, _, w0, h, near0, _, xb, xt, tob, bottom, top, oblique, inside) = qr_core(
        yx, yy, yz, ex, ey, ez, rho, sx, sy, sz, ss, iss
    )
    if r2sq * iss <= PARALLEL_SIN2:
        return 0.0, 0.0, WHERE_PARALLEL
    if inside:
        return clamp01(h / (r2sq * rho)), clamp01(-w0 / r2sq), WHERE_C
    if bottom <= top and bottom <= oblique:
        return clamp01((xb - x00) / rho), 0.0, WHERE_A if xb == 0.0 and x00 < 0.0 else WHERE_VERTEX
    if top <= oblique:
        return clamp01((xt - x01) / rho), 1.0, WHERE_B if xt == 0.0 and x01 < 0.0 else WHERE_VERTEX
    where = WHERE_VERTEX
    if 0.0 < tob < 1.0:
        where = WHERE_D3 if near0 else WHERE_E3
    return (0.0 if near0 else 1.0), tob, where


@njit(cache=True, error_model="numpy")
def point_row(T, i, row, j0):
    """row[j] for j >= j0: squared distance from the point p_i (zero-length segment i) to segment j."""
    for j in range(j0, T.shape[1]):
        yx = T[PX, i] - T[PX, j]
        yy = T[PY, i] - T[PY, j]
        yz = T[PZ, i] - T[PZ, j]
        t = 0.0
        if T[SS, j] > LEN2_TINY:
            t = point_segment_param(yx, yy, yz, T[SX, j], T[SY, j], T[SZ, j], T[SS, j])
        row[j] = gap2(yx, yy, yz, 0.0, 0.0, 0.0, T[SX, j], T[SY, j], T[SZ, j], 0.0, t)


@njit(cache=True, error_model="numpy")
def all_pairs_qr_kernel(P, U, out):
    """out (k, k): squared distance of segments i < j in the strict upper triangle, zeros elsewhere.

    P, U are (k, 3) start and end points [m]; returns OK, NONFINITE or SHAPE.
    """
    k = P.shape[0]
    status, T = square_output_table(P, U, out)
    if status != OK:
        return status
    px, py, pz, sx, sy, sz, ss, iss = T[PX], T[PY], T[PZ], T[SX], T[SY], T[SZ], T[SS], T[ISS]
    for i in range(k):
        row = upper_row(out, i)
        if ss[i] <= LEN2_TINY:
            point_row(T, i, row, i + 1)
            continue
        rho = np.sqrt(ss[i])
        ex = sx[i] / rho
        ey = sy[i] / rho
        ez = sz[i] / rho
        ax, ay, az = px[i], py[i], pz[i]
        flagged = 0
        for j in range(i + 1, k):  # straight-line code: LLVM vectorises this loop
            d2 = qr_d2(ax - px[j], ay - py[j], az - pz[j], ex, ey, ez, rho, sx[j], sy[j], sz[j], ss[j], iss[j])
            row[j] = d2
            flagged += d2 < 0.0
        if flagged:  # the rare near-parallel or nearly touching pairs
            for j in range(i + 1, k):
                if row[j] < 0.0:
                    row[j] = robust_pair_d2(T, i, j)
    return OK


@njit(cache=True, error_model="numpy")
def qr_where_histogram(P, U, counts):
    """counts[w] += number of pairs i < j whose closest point lies at w (WHERE_* codes)."""
    k = P.shape[0]
    if counts.shape[0] < len(WHERE_NAMES):
        return SHAPE
    T = np.empty((TABLE_ROWS, k))
    status = pack_segments(P, U, T)
    if status != OK:
        return status
    for i in range(k):
        if T[SS, i] <= LEN2_TINY:
            counts[WHERE_POINT] += k - 1 - i
            continue
        rho = np.sqrt(T[SS, i])
        for j in range(i + 1, k):
            _, _, w = qr_params(
                T[PX, i] - T[PX, j],
                T[PY, i] - T[PY, j],
                T[PZ, i] - T[PZ, j],
                T[SX, i] / rho,
                T[SY, i] / rho,
                T[SZ, i] / rho,
                rho,
                T[SX, j],
                T[SY, j],
                T[SZ, j],
                T[SS, j],
                T[ISS, j],
            )
            counts[w] += 1
    return OK
