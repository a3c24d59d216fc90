"""Numba kernels of the laser pipeline: filters, background test, segmentation, legs, pairing.

Private: the public wrappers live in :mod:`.filters`, :mod:`.background`, :mod:`.legs`,
:mod:`.people` and :mod:`.pipeline`. Every kernel works on plain float64 / int64 arrays that the
caller allocates once, writes its outputs in place and allocates nothing on the per-scan path
(except :func:`pair_legs`, which runs only when unassigned legs are left over). Each kernel has
a plain-numpy reference in ``tests/perception/laser``.

Range conventions inside the kernels: ``r > 0`` is a range [m]; ``r == 0`` is "unknown" (no echo,
a hole that segmentation may bridge); ``r < 0`` marks a beam that has an echo but is excluded
(a background beam during clustering: a break that segmentation never bridges).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Status codes the range checks return (OK, NONFINITE, NEGATIVE); the wrappers turn them into typed errors.
from ..._kernel_call import NEGATIVE, NONFINITE, OK

#: Layout of the packed parameter vector (see :meth:`LaserConfig.packed`).
(
    P_CLIP,
    P_ALPHA,
    P_RESET,
    P_HOLD,
    P_NAVG,
    P_GAP,
    P_HOLES,
    P_MARGIN,
    P_RADIUS,
    P_WMIN,
    P_WMAX,
    P_WMERGED,
    P_MINPTS,
    P_SPLIT,
    P_METHOD,
    P_DTHETA,
) = range(16)
N_PARAMS = 16

#: Columns of the leg-candidate table: centre x, y in the scanner frame [m], kind, number of
#: points, width [m], first and last beam index, range and angle of the minimum (eq. 3.13 input),
#: row of the other half of a merged blob (-1 for a leg of its own).
C_X, C_Y, C_KIND, C_NPTS, C_WIDTH, C_FIRST, C_LAST, C_RMIN, C_THETA, C_PARTNER = range(10)
N_COLS = 10
#: Candidate kinds: one leg; one half of a blob of two merged legs (the rows come in pairs).
KIND_LEG, KIND_MERGED = 1, 2
#: Leg-centre methods: thesis eq. 3.13 at the minimum of the filtered curve; known-radius circle
#: fit; silhouette bearing with the range of a known-radius circle (see :func:`silhouette_centre`).
METHOD_MINIMUM, METHOD_CIRCLE, METHOD_SILHOUETTE = 0, 1, 2
#: Most candidates one scan can report (the rest are dropped, nearest-first is not guaranteed).
MAX_CANDIDATES = 128
#: Pieces a cluster may be split into by the minima search.
_MAX_PIECES = 32
#: Largest leg count paired exactly (bitmask dynamic programme); more are paired greedily.
EXACT_PAIRING_MAX = 14


@njit(cache=True)
def check_ranges(meas):
    """(status, index): NONFINITE or NEGATIVE at the first bad beam, else (OK, -1)."""
    for i in range(meas.shape[0]):
        v = meas[i]
        if v - v != 0.0:  # NaN or +-inf
            return NONFINITE, i
        if v < 0.0:
            return NEGATIVE, i
    return OK, -1


@njit(cache=True)
def temporal_lpf(meas, clip, alpha, reset, hold, state, age, out):
    """Eq. 3.11 per beam with no-echo handling and a jump reset; returns the number of echoes.

    ``meas`` (n,) measured ranges [m] (0 = no echo), clipped to ``clip``. With an echo:
    ``r = alpha r_meas + (1 - alpha) r_prev`` when the beam has a previous value that is at
    most ``hold`` scans old and within ``reset`` [m] of the new reading, else ``r = r_meas``
    (a new surface: no smearing between a leg and the wall behind it). Without an echo the
    output is 0 (unknown: never averaged in, never "free"), the state keeps its last value
    and ages by one scan. ``state`` (n,) and ``age`` (n,) hold the filter between scans.
    """
    n_valid = 0
    for i in range(meas.shape[0]):
        v = meas[i]
        if v > clip:
            v = clip
        if v > 0.0:
            s = state[i]
            if s > 0.0 and age[i] <= hold and abs(v - s) <= reset:
                s = alpha * v + (1.0 - alpha) * s
            else:
                s = v
            state[i] = s
            age[i] = 0.0
            out[i] = s
            n_valid += 1
        else:
            age[i] += 1.0
            out[i] = 0.0
    return n_valid


@njit(cache=True)
def segment(r, cosa, sina, gap, holes, labels, first, last):
    """Label runs of beams that lie on one surface; returns the number of segments.

    Beams with ``r > 0`` are points ``r (cos a, sin a)``. Two consecutive such beams join one
    segment when their points are at most ``gap`` [m] apart (Euclidean) and at most ``holes``
    unknown beams (``r == 0``) lie between them; a beam with ``r < 0`` always breaks. ``labels``
    (n,) receives the segment index or -1; ``first``/``last`` (>= number of segments) the first and
    last beam of each segment.
    """
    nseg = 0
    prev = -1
    g2 = gap * gap
    for i in range(r.shape[0]):
        v = r[i]
        if v <= 0.0:
            labels[i] = -1
            if v < 0.0:
                prev = -1
            continue
        join = False
        if prev >= 0 and i - prev - 1 <= holes:
            w = r[prev]
            dx = v * cosa[i] - w * cosa[prev]
            dy = v * sina[i] - w * sina[prev]
            join = dx * dx + dy * dy <= g2
        if join:
            labels[i] = nseg - 1
            last[nseg - 1] = i
        else:
            labels[i] = nseg
            first[nseg] = i
            last[nseg] = i
            nseg += 1
        prev = i
    return nseg


@njit(cache=True)
def moving_average(r, labels, first, last, n_avg, out):
    """Eq. 3.12 centred on each beam and kept inside its segment.

    ``out[i]`` is the mean of ``r[j]`` over the beams j of i's segment with ``|j - i| <= h``,
    ``h = min(n_avg // 2, i - first, last - i)``: the window shrinks symmetrically at a segment's
    ends, so it never reaches across a range jump or a no-echo gap and its centre stays on beam
    i. Unknown beams inside a segment are skipped (not averaged in as 0). Beams outside any
    segment get 0.
    """
    half = n_avg // 2
    for i in range(r.shape[0]):
        lab = labels[i]
        if lab < 0:
            out[i] = 0.0
            continue
        h = min(half, i - first[lab], last[lab] - i)
        s = 0.0
        c = 0
        for j in range(i - h, i + h + 1):
            if labels[j] == lab:
                s += r[j]
                c += 1
        out[i] = s / c
    return 0


@njit(cache=True)
def foreground(r_s, bg, clip, margin, out):
    """Background test; returns the number of foreground beams.

    A beam is foreground when its smoothed range ``r_s`` lies more than ``margin`` [m] in front
    of ``min(bg, clip)``. ``out`` receives ``r_s`` there (clusters are cut on the smoothed
    ranges: fewer false cuts by noise, and eq. 3.12 does not smooth across real jumps), -1 for
    echoes that are not foreground (breaks for the clustering) and 0 for unknown beams.
    """
    n = 0
    for i in range(r_s.shape[0]):
        v = r_s[i]
        if v <= 0.0:
            out[i] = 0.0
            continue
        lim = bg[i]
        if clip < lim:
            lim = clip
        if v < lim - margin:
            out[i] = v
            n += 1
        else:
            out[i] = -1.0
    return n


@njit(cache=True)
def dilate_min(b, w, out):
    """``out[i] = min(b[i - w .. i + w])`` (clipped at the ends): a background that tolerates
    ``w`` beams of angular jitter at the edges of furniture."""
    n = b.shape[0]
    for i in range(n):
        m = b[i]
        for j in range(max(0, i - w), min(n, i + w + 1)):
            if b[j] < m:
                m = b[j]
        out[i] = m
    return 0


@njit(cache=True)
def learn_background(scans, min_fraction, out):
    """Per-beam static background from k scans (k, n) of an empty cell; returns (status, index).

    ``out[i]`` is the median of beam i's echoes (readings > 0), or +inf (no static surface: any
    echo there is foreground) when fewer than ``min_fraction * k`` scans had one. Status
    NONFINITE or NEGATIVE with the flat index of the first bad reading, else (OK, -1).
    """
    k, n = scans.shape
    for a in range(k):
        for i in range(n):
            v = scans[a, i]
            if v - v != 0.0:
                return NONFINITE, a * n + i
            if v < 0.0:
                return NEGATIVE, a * n + i
    buf = np.empty(k)
    need = min_fraction * k
    for i in range(n):
        c = 0
        for a in range(k):
            v = scans[a, i]
            if v > 0.0:
                buf[c] = v
                c += 1
        if c == 0 or c < need:
            out[i] = np.inf
            continue
        s = np.sort(buf[:c])
        if c % 2 == 1:
            out[i] = s[c // 2]
        else:
            out[i] = 0.5 * (s[c // 2 - 1] + s[c // 2])
    return OK, -1


@njit(cache=True)
def _piece_width(r, cosa, sina, labels, lab, a, b):
    """(number of points, chord width [m], first, last) of the cluster-``lab`` beams in [a, b]."""
    i0 = -1
    i1 = -1
    npts = 0
    for j in range(a, b + 1):
        if labels[j] == lab:
            if i0 < 0:
                i0 = j
            i1 = j
            npts += 1
    if npts == 0:
        return 0, 0.0, -1, -1
    dx = r[i1] * cosa[i1] - r[i0] * cosa[i0]
    dy = r[i1] * sina[i1] - r[i0] * sina[i0]
    return npts, math.sqrt(dx * dx + dy * dy), i0, i1


@njit(cache=True)
def find_split(r_s, labels, lab, a, b, radius, dtheta, depth_min):
    """The beam at which to split the piece [a, b] of cluster ``lab`` into two legs, or -1.

    The thesis' minima idea (sec. 3.2.1.4, minima as peaks of the mirrored curve): local minima
    of the smoothed range ``r_s`` (each the lowest beam within half a leg radius either side) are
    leg fronts; between two consecutive minima the highest beam is the ridge where the legs
    meet. The ridge of greatest depth (ridge range minus the higher of its two minima) is
    returned if that depth is at least ``depth_min`` [m].
    """
    best = -1
    best_depth = depth_min
    prev_min = -1
    for j in range(a, b + 1):
        if labels[j] != lab:
            continue
        v = r_s[j]
        w = int(math.ceil(0.5 * radius / (v * dtheta)))
        is_min = True
        for k in range(max(a, j - w), min(b, j + w) + 1):
            if labels[k] == lab and (r_s[k] < v or (r_s[k] == v and k < j)):
                is_min = False
                break
        if not is_min:
            continue
        if prev_min >= 0:
            ridge = -1
            top = -1.0
            for k in range(prev_min + 1, j):
                if labels[k] == lab and r_s[k] > top:
                    top = r_s[k]
                    ridge = k
            if ridge >= 0:
                depth = top - max(r_s[prev_min], v)
                if depth >= best_depth:
                    best_depth = depth
                    best = ridge
        prev_min = j
    return best


@njit(cache=True)
def fit_leg_circle(r_t, cosa, sina, labels, lab, a, b, radius, cx0, cy0):
    """Centre (x, y) of the circle of known ``radius`` that best fits the piece's points.

    Gauss-Newton on ``sum (|p_j - c| - radius)^2`` from the eq. 3.13 estimate (cx0, cy0). Falls
    back to that start when the fit is singular, leaves the scanner side of the points (centre
    nearer than the nearest point) or moves more than one radius.
    """
    cx = cx0
    cy = cy0
    rmin = np.inf
    for j in range(a, b + 1):
        if labels[j] == lab and r_t[j] < rmin:
            rmin = r_t[j]
    for _ in range(50):
        a11 = 0.0
        a12 = 0.0
        a22 = 0.0
        g1 = 0.0
        g2 = 0.0
        for j in range(a, b + 1):
            if labels[j] != lab:
                continue
            dx = r_t[j] * cosa[j] - cx
            dy = r_t[j] * sina[j] - cy
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-12:
                continue
            jx = -dx / d
            jy = -dy / d
            e = d - radius
            a11 += jx * jx
            a12 += jx * jy
            a22 += jy * jy
            g1 += jx * e
            g2 += jy * e
        det = a11 * a22 - a12 * a12
        if det <= 1e-12 * (a11 + a22) * (a11 + a22) or det <= 0.0:
            return cx0, cy0
        sx = -(a22 * g1 - a12 * g2) / det
        sy = -(a11 * g2 - a12 * g1) / det
        cx += sx
        cy += sy
        if sx * sx + sy * sy < 1e-24:
            break
    if math.sqrt(cx * cx + cy * cy) <= rmin or (cx - cx0) ** 2 + (cy - cy0) ** 2 > radius * radius:
        return cx0, cy0
    return cx, cy


@njit(cache=True)
def side_occluded(r_s, edge, step, holes):
    """True when the first echo next to beam ``edge`` (looking ``step`` = -1 or +1, across at most
    ``holes`` no-echo beams) is nearer than the edge: something in front hides that side."""
    j = edge + step
    k = 0
    while 0 <= j < r_s.shape[0] and r_s[j] == 0.0 and k < holes:
        j += step
        k += 1
    if j < 0 or j >= r_s.shape[0]:
        return False
    return 0.0 < r_s[j] < r_s[edge]


@njit(cache=True)
def range_along(r_t, angles, labels, lab, a, b, radius, beta):
    """Distance D [m] of a circle centre on bearing ``beta`` that puts the points on the circle:
    mean over the points of ``r cos(phi) + sqrt(radius^2 - (r sin(phi))^2)``, phi = angle - beta
    (the square root taken as 0 for points outside the circle's silhouette)."""
    s = 0.0
    c = 0
    for j in range(a, b + 1):
        if labels[j] != lab:
            continue
        phi = angles[j] - beta
        r = r_t[j]
        q = radius * radius - (r * math.sin(phi)) ** 2
        s += r * math.cos(phi) + (math.sqrt(q) if q > 0.0 else 0.0)
        c += 1
    return s / c


@njit(cache=True)
def silhouette_centre(r_t, r_s, angles, labels, lab, i0, i1, radius, dtheta, holes, left_cut, right_cut):
    """Leg centre from its silhouette: (bearing, distance, ok).

    The beams that hit a leg are exactly those inside its silhouette, whatever the range noise,
    so the silhouette's edges (half a beam outside the first and last beam) give the bearing:
    their midpoint when both edges are free; the free edge turned inwards by ``asin(radius / D)``
    when the other is hidden behind something nearer (or is the cut of a minima split). The
    distance D is :func:`range_along` on that bearing. ``ok`` is False when both edges are hidden.
    """
    lo = left_cut or side_occluded(r_s, i0, -1, holes)
    hi = right_cut or side_occluded(r_s, i1, 1, holes)
    if lo and hi:
        return 0.0, 0.0, False
    th_lo = angles[i0] - 0.5 * dtheta
    th_hi = angles[i1] + 0.5 * dtheta
    if not lo and not hi:
        beta = 0.5 * (th_lo + th_hi)
        return beta, range_along(r_t, angles, labels, lab, i0, i1, radius, beta), True
    rmin = np.inf
    for j in range(i0, i1 + 1):
        if labels[j] == lab and r_s[j] < rmin:
            rmin = r_s[j]
    d = rmin + radius
    beta = 0.0
    for _ in range(3):
        half = math.asin(min(1.0, radius / d))
        beta = th_lo + half if hi else th_hi - half
        d = range_along(r_t, angles, labels, lab, i0, i1, radius, beta)
    return beta, d, True


@njit(cache=True)
def leg_centre(r_t, r_s, angles, cosa, sina, labels, lab, i0, i1, radius, dtheta, holes, cut_l, cut_r, method):
    """Centre (x, y) of the leg whose points are the cluster-``lab`` beams in [i0, i1], and the
    range and angle (r, th) of its minimum; ``cut_l``/``cut_r``: that side is a cut, not an edge."""
    m = -1
    rm = np.inf
    for j in range(i0, i1 + 1):
        if labels[j] == lab and r_s[j] < rm:
            rm = r_s[j]
            m = j
    th = angles[m]
    cx = (rm + radius) * cosa[m]  # eq. 3.13
    cy = (rm + radius) * sina[m]
    if method == METHOD_SILHOUETTE:
        beta, dist, ok = silhouette_centre(r_t, r_s, angles, labels, lab, i0, i1, radius, dtheta, holes, cut_l, cut_r)
        if ok:
            cx = dist * math.cos(beta)
            cy = dist * math.sin(beta)
        else:
            cx, cy = fit_leg_circle(r_t, cosa, sina, labels, lab, i0, i1, radius, cx, cy)
    elif method == METHOD_CIRCLE:
        cx, cy = fit_leg_circle(r_t, cosa, sina, labels, lab, i0, i1, radius, cx, cy)
    return cx, cy, rm, th


@njit(cache=True)
def _emit(cand, nc, kind, cx, cy, npts, width, i0, i1, rmin, theta):
    if nc >= cand.shape[0]:
        return nc
    cand[nc, C_PARTNER] = -1.0
    cand[nc, C_X] = cx
    cand[nc, C_Y] = cy
    cand[nc, C_KIND] = kind
    cand[nc, C_NPTS] = npts
    cand[nc, C_WIDTH] = width
    cand[nc, C_FIRST] = i0
    cand[nc, C_LAST] = i1
    cand[nc, C_RMIN] = rmin
    cand[nc, C_THETA] = theta
    return nc + 1


@njit(cache=True)
def leg_candidates(r_t, r_s, angles, cosa, sina, labels, first, last, nclusters, params, cand):
    """Leg candidates of the foreground clusters; returns how many rows of ``cand`` it wrote.

    Per cluster (labels/first/last from :func:`segment` of the foreground ranges): pieces wider
    than one leg are split at the deepest ridge between two range minima (:func:`find_split`),
    recursively; a piece with at least ``P_MINPTS`` points is a leg when its chord width lies in
    [``P_WMIN``, ``P_WMAX``], a merged pair of legs when it is wider (up to ``P_WMERGED``) and
    cannot be split; a narrower one (down to half ``P_WMIN``) is a leg when exactly one of its
    sides is hidden behind something nearer (:func:`side_occluded`: the other leg). Leg centre
    (:func:`leg_centre`): eq. 3.13 at the minimum of ``r_s`` (``P_METHOD`` 0), the known-radius
    circle fit of the ``r_t`` points started there (1), or the silhouette bearing with the
    known-radius range (2, :func:`silhouette_centre`; the circle fit where both edges are hidden).
    Widths use ``r_s``. A merged blob is halved at its angular middle and reported as two
    ``KIND_MERGED`` rows that name each other in ``C_PARTNER``; each half is centred like a leg
    whose inner side is a cut (so two people's legs that touch are not one person).
    """
    radius = params[P_RADIUS]
    wmin = params[P_WMIN]
    wmax = params[P_WMAX]
    wmerged = params[P_WMERGED]
    minpts = params[P_MINPTS]
    depth = params[P_SPLIT]
    dtheta = params[P_DTHETA]
    method = int(params[P_METHOD])
    holes = int(params[P_HOLES])
    stack_a = np.empty(_MAX_PIECES, np.int64)
    stack_b = np.empty(_MAX_PIECES, np.int64)
    stack_l = np.empty(_MAX_PIECES, np.bool_)
    stack_r = np.empty(_MAX_PIECES, np.bool_)
    nc = 0
    for lab in range(nclusters):
        stack_a[0] = first[lab]
        stack_b[0] = last[lab]
        stack_l[0] = False
        stack_r[0] = False
        top = 1
        while top > 0:
            top -= 1
            a = stack_a[top]
            b = stack_b[top]
            cut_l = stack_l[top]
            cut_r = stack_r[top]
            npts, width, i0, i1 = _piece_width(r_s, cosa, sina, labels, lab, a, b)
            if npts < minpts:
                continue
            if width > wmax:
                k = find_split(r_s, labels, lab, i0, i1, radius, dtheta, depth)
                if k >= 0 and top + 2 <= _MAX_PIECES:
                    stack_a[top] = i0
                    stack_b[top] = k - 1
                    stack_l[top] = cut_l
                    stack_r[top] = True
                    stack_a[top + 1] = k + 1
                    stack_b[top + 1] = i1
                    stack_l[top + 1] = True
                    stack_r[top + 1] = cut_r
                    top += 2
                    continue
                if width > wmerged:
                    continue
                # two legs in one blob: halve it at its angular middle; each half is a leg whose
                # inner side is a cut (its centre comes from the outer edge)
                if nc + 2 > cand.shape[0]:
                    continue
                mid = 0.5 * (angles[i0] + angles[i1])
                km = i0
                for j in range(i0, i1 + 1):
                    if labels[j] == lab and angles[j] <= mid:
                        km = j
                k1 = km + 1
                while k1 < i1 and labels[k1] != lab:
                    k1 += 1
                n1, w1, a1, b1 = _piece_width(r_s, cosa, sina, labels, lab, i0, km)
                n2, w2, a2, b2 = _piece_width(r_s, cosa, sina, labels, lab, k1, i1)
                x1, y1, rm1, th1 = leg_centre(
                    r_t, r_s, angles, cosa, sina, labels, lab, a1, b1, radius, dtheta, holes, cut_l, True, method
                )
                x2, y2, rm2, th2 = leg_centre(
                    r_t, r_s, angles, cosa, sina, labels, lab, a2, b2, radius, dtheta, holes, True, cut_r, method
                )
                nc = _emit(cand, nc, KIND_MERGED, x1, y1, n1, w1, a1, b1, rm1, th1)
                nc = _emit(cand, nc, KIND_MERGED, x2, y2, n2, w2, a2, b2, rm2, th2)
                cand[nc - 2, C_PARTNER] = nc - 1
                cand[nc - 1, C_PARTNER] = nc - 2
                continue
            if width < wmin:
                # a sliver of a leg hidden on exactly one side by something nearer (the other leg)
                lo = cut_l or side_occluded(r_s, i0, -1, holes)
                hi = cut_r or side_occluded(r_s, i1, 1, holes)
                if lo == hi or width < 0.5 * wmin:
                    continue
            cx, cy, rm, th = leg_centre(
                r_t, r_s, angles, cosa, sina, labels, lab, i0, i1, radius, dtheta, holes, cut_l, cut_r, method
            )
            nc = _emit(cand, nc, KIND_LEG, cx, cy, npts, width, i0, i1, rm, th)
    return nc


@njit(cache=True)
def process_scan(
    meas, angles, cosa, sina, bg, params, state, age, r_t, r_s, r_fg, labels, first, last, labels2, first2, last2, cand
):
    """One scan through every kernel stage; returns (status, count, n_valid, n_foreground).

    Stages: range check, clipping and eq. 3.11 (:func:`temporal_lpf`), surface segmentation
    (:func:`segment`), eq. 3.12 inside segments (:func:`moving_average`), background test
    (:func:`foreground`), foreground clustering (:func:`segment` again: the background beams
    break clusters, unknown beams up to ``P_HOLES`` are bridged) and leg candidates
    (:func:`leg_candidates`). ``count`` is the number of candidates, or the bad beam's index
    when status is not OK (then no state was changed).
    """
    st, idx = check_ranges(meas)
    if st != OK:
        return st, idx, 0, 0
    n_valid = temporal_lpf(meas, params[P_CLIP], params[P_ALPHA], params[P_RESET], params[P_HOLD], state, age, r_t)
    gap = params[P_GAP]
    holes = int(params[P_HOLES])
    segment(r_t, cosa, sina, gap, holes, labels, first, last)
    moving_average(r_t, labels, first, last, int(params[P_NAVG]), r_s)
    n_fg = foreground(r_s, bg, params[P_CLIP], params[P_MARGIN], r_fg)
    ncl = segment(r_fg, cosa, sina, gap, holes, labels2, first2, last2)
    nc = leg_candidates(r_t, r_s, angles, cosa, sina, labels2, first2, last2, ncl, params, cand)
    return OK, nc, n_valid, n_fg


@njit(cache=True)
def pair_legs(xy, max_pair, partner):
    """Pair legs (m, 2) into people globally; returns the number of pairs.

    Among pairings with every ``d_ij <= max_pair`` [m], the one with the most pairs and, among
    those, the smallest total distance: it maximises ``sum over pairs (m max_pair + max_pair -
    d_ij)``, exactly, by dynamic programming over subsets, for m <= :data:`EXACT_PAIRING_MAX`;
    larger sets are paired greedily by increasing distance.
    ``partner[i]`` receives the index of i's partner or -1.
    """
    m = xy.shape[0]
    for i in range(m):
        partner[i] = -1
    if m < 2:
        return 0
    d = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            d[i, j] = math.sqrt((xy[i, 0] - xy[j, 0]) ** 2 + (xy[i, 1] - xy[j, 1]) ** 2)
    npairs = 0
    if m > EXACT_PAIRING_MAX:
        order = np.argsort(d.ravel())
        for f in order:
            i = f // m
            j = f % m
            if i >= j or d[i, j] > max_pair:
                continue
            if partner[i] < 0 and partner[j] < 0:
                partner[i] = j
                partner[j] = i
                npairs += 1
        return npairs
    bonus = m * max_pair + max_pair  # > any sum of (max_pair - d): more pairs always win
    full = (1 << m) - 1
    best = np.zeros(full + 1)
    choice = np.full(full + 1, -1, np.int64)
    for mask in range(1, full + 1):
        i = 0
        while not (mask >> i) & 1:
            i += 1
        rest = mask ^ (1 << i)
        v = best[rest]
        c = -1
        for j in range(i + 1, m):
            if (rest >> j) & 1 and d[i, j] <= max_pair:
                w = bonus - d[i, j] + best[rest ^ (1 << j)]
                if w > v:
                    v = w
                    c = j
        best[mask] = v
        choice[mask] = c
    mask = full
    while mask:
        i = 0
        while not (mask >> i) & 1:
            i += 1
        j = choice[mask]
        mask ^= 1 << i
        if j >= 0:
            partner[i] = j
            partner[j] = i
            mask ^= 1 << j
            npairs += 1
    return npairs
