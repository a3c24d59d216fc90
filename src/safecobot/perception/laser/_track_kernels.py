"""Numba kernels of the people tracker (:mod:`.people`): assignment, Kalman steps, track table.

The tracker's state is one float64 table, a row per track (``T_*`` columns), plus a few scalars
(``S_*``), so a whole scan's tracking (predict, assign, correct, start, confirm, drop) is one
compiled call of :func:`track_update`. ``tests/perception/laser/reference_tracker.py`` is the
same algorithm in plain Python with ``scipy.optimize.linear_sum_assignment``; the tests hold the
two to 1e-9 on twin scenes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels import C_PARTNER, C_X, C_Y, pair_legs

#: Track table columns: torso state and isotropic covariance (scanner frame), bookkeeping, the two
#: leg slots (a, b), the legs' last separation, what this scan saw (count and up to two centres).
(
    T_X,
    T_Y,
    T_VX,
    T_VY,
    T_P11,
    T_P12,
    T_P22,
    T_HITS,
    T_MISSES,
    T_TSEEN,
    T_BORN,
    T_ID,
    T_CONF,
    T_LAX,
    T_LAY,
    T_LBX,
    T_LBY,
    T_SEP,
    T_SEEN,
    T_NL,
    T_L1X,
    T_L1Y,
    T_L2X,
    T_L2Y,
) = range(24)
N_TCOLS = 24
#: Tracks kept at most (further new people are not started).
MAX_TRACKS = 32
#: Tracker scalars: track count, next public id, serial of the last track, time of the last scan,
#: whether there was one.
S_N, S_NEXT_ID, S_SERIAL, S_T, S_HAS_T = range(5)
N_SCALARS = 5
#: Tracker parameters (see :meth:`LaserConfig.tracker_packed`).
(
    Q_GATE,
    Q_HALF_PAIR,
    Q_RADIUS,
    Q_ACCEL,
    Q_SIG_PAIR,
    Q_SIG_SINGLE,
    Q_SIG_MERGED,
    Q_SIG_WEAK,
    Q_WALK,
    Q_NEW_MIN,
    Q_CONFIRM,
    Q_COAST,
    Q_MAX_PAIR,
) = range(13)
N_QPARAMS = 13
#: Support of a scan for the confidence average, and the average's weight.
SUPPORT_PAIR, SUPPORT_MERGED, SUPPORT_SINGLE, SUPPORT_WEAK = 1.0, 0.8, 0.6, 0.3
CONF_GAIN = 0.3
#: Cost of a forbidden assignment.
BIG = 1e6

# support kinds returned by single_leg_torso
_SINGLE, _WEAK, _COAST = 0, 1, 2


@njit(cache=True)
def hungarian(cost, col_of_row):
    """Minimum-cost assignment of the rows of ``cost`` (r, c) to distinct columns.

    Shortest augmenting paths with potentials (Kuhn-Munkres, O(n^2 m)); the matrix is transposed
    internally when it has more rows than columns. ``col_of_row[i]`` receives row i's column or
    -1 (only when r > c). Returns the total cost.
    """
    r, c = cost.shape
    tr = r > c
    n = c if tr else r
    m = r if tr else c
    u = np.zeros(n + 1)
    v = np.zeros(m + 1)
    p = np.zeros(m + 1, np.int64)
    way = np.zeros(m + 1, np.int64)
    minv = np.empty(m + 1)
    used = np.empty(m + 1, np.bool_)
    for i in range(1, n + 1):
        p[0] = i
        j0 = 0
        minv[:] = np.inf
        used[:] = False
        while True:
            used[j0] = True
            i0 = p[j0]
            delta = np.inf
            j1 = 0
            for j in range(1, m + 1):
                if not used[j]:
                    cur = (cost[j - 1, i0 - 1] if tr else cost[i0 - 1, j - 1]) - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j] = cur
                        way[j] = j0
                    if minv[j] < delta:
                        delta = minv[j]
                        j1 = j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while True:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
            if j0 == 0:
                break
    for i in range(r):
        col_of_row[i] = -1
    total = 0.0
    for j in range(1, m + 1):
        if p[j] != 0:
            if tr:  # rows of the transposed problem are the original columns
                col_of_row[j - 1] = p[j] - 1
                total += cost[j - 1, p[j] - 1]
            else:
                col_of_row[p[j] - 1] = j - 1
                total += cost[p[j] - 1, j - 1]
    return total


@njit(cache=True)
def kf_predict(row, dt, q):
    """Constant-velocity prediction of one track row by dt [s]; the leg slots move along."""
    if dt <= 0.0:
        return
    dx = row[T_VX] * dt
    dy = row[T_VY] * dt
    row[T_X] += dx
    row[T_Y] += dy
    row[T_LAX] += dx
    row[T_LAY] += dy
    row[T_LBX] += dx
    row[T_LBY] += dy
    p11 = row[T_P11]
    p12 = row[T_P12]
    p22 = row[T_P22]
    row[T_P11] = p11 + 2.0 * dt * p12 + dt * dt * p22 + q * dt**3 / 3.0
    row[T_P12] = p12 + dt * p22 + q * dt * dt / 2.0
    row[T_P22] = p22 + q * dt


@njit(cache=True)
def kf_correct(row, zx, zy, sigma):
    """Kalman update with a torso measurement (zx, zy) of isotropic noise sigma [m]; beyond 3
    sigma the noise is inflated so that the innovation counts as 3 sigma (Huber-like)."""
    ex = zx - row[T_X]
    ey = zy - row[T_Y]
    s = row[T_P11] + sigma * sigma
    e2 = ex * ex + ey * ey
    if e2 > 9.0 * s:
        s = e2 / 9.0
    k1 = row[T_P11] / s
    k2 = row[T_P12] / s
    row[T_X] += k1 * ex
    row[T_Y] += k1 * ey
    row[T_VX] += k2 * ex
    row[T_VY] += k2 * ey
    p11 = row[T_P11]
    p12 = row[T_P12]
    row[T_P11] = (1.0 - k1) * p11
    row[T_P12] = (1.0 - k1) * p12
    row[T_P22] = row[T_P22] - k2 * p12


@njit(cache=True)
def in_shadow(cx, cy, hx, hy, rho):
    """Does a leg at (hx, hy) lie in the shadow of the leg at (cx, cy), seen from the scanner?
    (Behind it, and the bearings closer than 1.5 x the sum of the legs' angular half-widths.)"""
    rc = math.hypot(cx, cy)
    rh = math.hypot(hx, hy)
    if rh <= rc:
        return False
    return abs(cx * hy - cy * hx) / (rc * rh) < (rho / rc + rho / rh) * 1.5


@njit(cache=True)
def single_leg_torso(row, cx, cy, hx, hy, q):
    """Torso measurement from one seen leg (cx, cy) and the other leg's predicted (hx, hy):
    (zx, zy, kind) with kind 0 (hidden behind the seen leg), 1 (weak) or 2 (coast)."""
    rc = math.hypot(cx, cy)
    ux = cx / rc
    uy = cy / rc
    rho = q[Q_RADIUS]
    half = q[Q_HALF_PAIR]
    if in_shadow(cx, cy, hx, hy, rho):
        w = min(1.0, math.hypot(row[T_VX], row[T_VY]) / q[Q_WALK])
        s = w * ((row[T_X] - cx) * ux + (row[T_Y] - cy) * uy) + (1.0 - w) * 0.5 * row[T_SEP]
        s = min(max(s, rho), half)
        return cx + s * ux, cy + s * uy, _SINGLE
    ex = row[T_X] - cx
    ey = row[T_Y] - cy
    e = math.hypot(ex, ey)
    reach = min(max(0.5 * row[T_SEP] + 0.1, rho + 0.05), half)  # farthest plausible torso from a leg
    if e > reach:
        return cx + ex * reach / e, cy + ey * reach / e, _WEAK
    return row[T_X], row[T_Y], _COAST


@njit(cache=True)
def _new_track(row, zx, zy, sigma, t, serial, lax, lay, lbx, lby):
    row[:] = 0.0
    row[T_X] = zx
    row[T_Y] = zy
    row[T_P11] = sigma * sigma
    row[T_P22] = 1.0  # velocity prior: 1 m/s 1-sigma
    row[T_HITS] = 1.0
    row[T_TSEEN] = t
    row[T_BORN] = serial
    row[T_CONF] = CONF_GAIN
    row[T_LAX] = lax
    row[T_LAY] = lay
    row[T_LBX] = lbx
    row[T_LBY] = lby
    row[T_SEP] = math.hypot(lax - lbx, lay - lby)


@njit(cache=True)
def track_update(cand, t, q, tracks, state):
    """One scan of tracking (see :mod:`.people`); returns the number of tracks in the table.

    ``cand`` (m, N_COLS): this scan's leg candidates (scanner frame); ``t`` [s]; ``q``
    (N_QPARAMS,) parameters; ``tracks`` (MAX_TRACKS, N_TCOLS) and ``state`` (N_SCALARS,) are
    read and updated in place. Rows 0 .. n-1 of ``tracks`` are the live tracks afterwards, in
    order of creation; a row reports a person when ``T_ID > 0``.
    """
    m = cand.shape[0]
    n = int(state[S_N])
    dt = t - state[S_T] if state[S_HAS_T] > 0.0 else 0.0
    state[S_T] = t
    state[S_HAS_T] = 1.0
    for k in range(n):
        kf_predict(tracks[k], dt, q[Q_ACCEL])
        tracks[k, T_NL] = 0.0
    used = np.zeros(m, np.bool_)
    slot_a = np.full(n, -1, np.int64)
    slot_b = np.full(n, -1, np.int64)
    # ---- assignment of legs to the tracks' leg slots (Hungarian method)
    if n > 0 and m > 0:
        cost = np.empty((m, 2 * n))
        for k in range(n):
            row = tracks[k]
            spread = 2.0 * math.sqrt(row[T_P11])
            gate = min(q[Q_GATE] + spread, 2.0 * q[Q_GATE])
            leg_gate = min(q[Q_HALF_PAIR] + spread, gate)
            for i in range(m):
                x = cand[i, C_X]
                y = cand[i, C_Y]
                ok = math.hypot(x - row[T_X], y - row[T_Y]) <= gate
                da = math.hypot(x - row[T_LAX], y - row[T_LAY])
                db = math.hypot(x - row[T_LBX], y - row[T_LBY])
                cost[i, 2 * k] = da if ok and da <= leg_gate else BIG
                cost[i, 2 * k + 1] = db if ok and db <= leg_gate else BIG
        col = np.empty(m, np.int64)
        hungarian(cost, col)
        for i in range(m):
            c = col[i]
            if c >= 0 and cost[i, c] < BIG:
                used[i] = True
                if c % 2 == 0:
                    slot_a[c // 2] = i
                else:
                    slot_b[c // 2] = i
        # ---- pair completion: a track that took one leg while its other leg is not explained by
        # the seen one's shadow takes the nearest free leg within max_pair of it (and within twice
        # the torso gate), so a track that drifted while coasting is pulled back by both legs
        for k in range(n):
            a = slot_a[k]
            b = slot_b[k]
            if (a < 0) == (b < 0):
                continue
            row = tracks[k]
            i = a if a >= 0 else b
            cx = cand[i, C_X]
            cy = cand[i, C_Y]
            hx = row[T_LBX] if a >= 0 else row[T_LAX]
            hy = row[T_LBY] if a >= 0 else row[T_LAY]
            if in_shadow(cx, cy, hx, hy, q[Q_RADIUS]):
                continue
            gate = 2.0 * min(q[Q_GATE] + 2.0 * math.sqrt(row[T_P11]), 2.0 * q[Q_GATE])
            best = -1
            dbest = q[Q_MAX_PAIR]
            for j in range(m):
                if used[j] or math.hypot(cand[j, C_X] - row[T_X], cand[j, C_Y] - row[T_Y]) > gate:
                    continue
                d = math.hypot(cand[j, C_X] - cx, cand[j, C_Y] - cy)
                if d <= dbest:
                    dbest = d
                    best = j
            if best >= 0:
                used[best] = True
                if a >= 0:
                    slot_b[k] = best
                else:
                    slot_a[k] = best
    # ---- corrections
    for k in range(n):
        row = tracks[k]
        a = slot_a[k]
        b = slot_b[k]
        if a < 0 and b < 0:
            row[T_SEEN] = 0.0
            row[T_MISSES] += 1.0
            row[T_CONF] -= CONF_GAIN * row[T_CONF]
            continue
        if a >= 0 and b >= 0:
            ax = cand[a, C_X]
            ay = cand[a, C_Y]
            bx = cand[b, C_X]
            by = cand[b, C_Y]
            zx = 0.5 * (ax + bx)  # eq. 3.14
            zy = 0.5 * (ay + by)
            if int(cand[a, C_PARTNER]) == b:
                kf_correct(row, zx, zy, q[Q_SIG_MERGED])
                row[T_NL] = 1.0
                row[T_L1X] = zx
                row[T_L1Y] = zy
                support = SUPPORT_MERGED
                seen = 1.0
            else:
                kf_correct(row, zx, zy, q[Q_SIG_PAIR])
                row[T_NL] = 2.0
                row[T_L1X] = ax
                row[T_L1Y] = ay
                row[T_L2X] = bx
                row[T_L2Y] = by
                row[T_SEP] = math.hypot(ax - bx, ay - by)
                support = SUPPORT_PAIR
                seen = 2.0
            row[T_LAX] = ax
            row[T_LAY] = ay
            row[T_LBX] = bx
            row[T_LBY] = by
        else:
            i = a if a >= 0 else b
            cx = cand[i, C_X]
            cy = cand[i, C_Y]
            if a >= 0:
                hx = row[T_LBX]
                hy = row[T_LBY]
            else:
                hx = row[T_LAX]
                hy = row[T_LAY]
            zx, zy, kind = single_leg_torso(row, cx, cy, hx, hy, q)
            if kind == _SINGLE:
                kf_correct(row, zx, zy, q[Q_SIG_SINGLE])
                support = SUPPORT_SINGLE
            elif kind == _WEAK:
                kf_correct(row, zx, zy, q[Q_SIG_WEAK])
                support = SUPPORT_WEAK
            else:
                support = SUPPORT_WEAK
            mx = 2.0 * row[T_X] - cx  # the unseen leg, mirrored about the torso
            my = 2.0 * row[T_Y] - cy
            if a >= 0:
                row[T_LAX] = cx
                row[T_LAY] = cy
                row[T_LBX] = mx
                row[T_LBY] = my
            else:
                row[T_LAX] = mx
                row[T_LAY] = my
                row[T_LBX] = cx
                row[T_LBY] = cy
            row[T_NL] = 1.0
            row[T_L1X] = cx
            row[T_L1Y] = cy
            seen = 1.0
        row[T_HITS] += 1.0
        row[T_MISSES] = 0.0
        row[T_TSEEN] = t
        row[T_SEEN] = seen
        row[T_CONF] += CONF_GAIN * (support - row[T_CONF])
    # ---- new tracks from the legs nobody took, paired globally
    nfree = 0
    for i in range(m):
        if not used[i]:
            nfree += 1
    if nfree >= 2:
        free = np.empty(nfree, np.int64)
        xy = np.empty((nfree, 2))
        f = 0
        for i in range(m):
            if not used[i]:
                free[f] = i
                xy[f, 0] = cand[i, C_X]
                xy[f, 1] = cand[i, C_Y]
                f += 1
        partner = np.empty(nfree, np.int64)
        pair_legs(xy, q[Q_MAX_PAIR], partner)
        for fa in range(nfree):
            fb = partner[fa]
            if fb <= fa:
                continue
            zx = 0.5 * (xy[fa, 0] + xy[fb, 0])
            zy = 0.5 * (xy[fa, 1] + xy[fb, 1])
            close = False
            for k in range(n):
                if math.hypot(tracks[k, T_X] - zx, tracks[k, T_Y] - zy) < q[Q_NEW_MIN]:
                    close = True
                    break
            if close or n >= tracks.shape[0]:
                continue
            merged = int(cand[free[fa], C_PARTNER]) == free[fb]
            state[S_SERIAL] += 1.0
            row = tracks[n]
            _new_track(
                row,
                zx,
                zy,
                q[Q_SIG_MERGED] if merged else q[Q_SIG_PAIR],
                t,
                state[S_SERIAL],
                xy[fa, 0],
                xy[fa, 1],
                xy[fb, 0],
                xy[fb, 1],
            )
            if merged:
                row[T_NL] = 1.0
                row[T_L1X] = zx
                row[T_L1Y] = zy
                row[T_SEEN] = 1.0
            else:
                row[T_NL] = 2.0
                row[T_L1X] = xy[fa, 0]
                row[T_L1Y] = xy[fa, 1]
                row[T_L2X] = xy[fb, 0]
                row[T_L2Y] = xy[fb, 1]
                row[T_SEEN] = 2.0
            n += 1
    # ---- confirm, drop, remove duplicates, compact
    keep = np.zeros(n, np.bool_)
    for k in range(n):
        row = tracks[k]
        if row[T_ID] == 0.0:
            if row[T_MISSES] >= 2.0:
                continue
            if row[T_HITS] >= q[Q_CONFIRM]:
                row[T_ID] = state[S_NEXT_ID]
                state[S_NEXT_ID] += 1.0
        elif t - row[T_TSEEN] > q[Q_COAST]:
            continue
        keep[k] = True
    close = 4.0 * q[Q_RADIUS]
    drop = np.zeros(n, np.bool_)
    for i in range(n):
        if not keep[i]:
            continue
        for j in range(i + 1, n):
            if not keep[j]:
                continue
            if math.hypot(tracks[i, T_X] - tracks[j, T_X], tracks[i, T_Y] - tracks[j, T_Y]) < close:
                ki = tracks[i, T_ID] if tracks[i, T_ID] > 0.0 else 1e18
                kj = tracks[j, T_ID] if tracks[j, T_ID] > 0.0 else 1e18
                if (ki, tracks[i, T_BORN]) < (kj, tracks[j, T_BORN]):
                    drop[j] = True
                else:
                    drop[i] = True
    w = 0
    for k in range(n):
        if keep[k] and not drop[k]:
            if w != k:
                tracks[w, :] = tracks[k, :]
            w += 1
    state[S_N] = w
    return w


#: Columns of the people report (:func:`report_people`): public id, torso in the base and the
#: scanner frame [m], velocity in the base frame [m/s], legs seen, leg centres reported (0-2),
#: confidence, then the leg centres in the base frame [m] (x1, y1, x2, y2).
(R_ID, R_TBX, R_TBY, R_TSX, R_TSY, R_VX, R_VY, R_SEEN, R_NL, R_CONF, R_L1X, R_L1Y, R_L2X, R_L2Y) = range(14)
N_RCOLS = 14


@njit(cache=True)
def report_people(tracks, n, coasting, pose, out):
    """Confirmed people of the track table in the base frame, nearest to the base first.

    ``pose`` = (x, y, cos yaw, sin yaw) of the scanner in the base frame (eq. 3.20 with a
    heading); tracks that saw no leg this scan are included when ``coasting``. Writes rows of
    ``out`` (``R_*`` columns) and returns how many.
    """
    px, py, c, s = pose[0], pose[1], pose[2], pose[3]
    k = 0
    for i in range(n):
        row = tracks[i]
        if row[T_ID] <= 0.0 or (not coasting and row[T_SEEN] == 0.0):
            continue
        o = out[k]
        o[R_ID] = row[T_ID]
        o[R_TSX] = row[T_X]
        o[R_TSY] = row[T_Y]
        o[R_TBX] = c * row[T_X] - s * row[T_Y] + px
        o[R_TBY] = s * row[T_X] + c * row[T_Y] + py
        o[R_VX] = c * row[T_VX] - s * row[T_VY]
        o[R_VY] = s * row[T_VX] + c * row[T_VY]
        o[R_SEEN] = row[T_SEEN]
        o[R_NL] = row[T_NL]
        o[R_CONF] = min(1.0, max(0.0, row[T_CONF]))
        o[R_L1X] = c * row[T_L1X] - s * row[T_L1Y] + px
        o[R_L1Y] = s * row[T_L1X] + c * row[T_L1Y] + py
        o[R_L2X] = c * row[T_L2X] - s * row[T_L2Y] + px
        o[R_L2Y] = s * row[T_L2X] + c * row[T_L2Y] + py
        # insertion sort by the distance to the base z axis
        j = k
        d = o[R_TBX] ** 2 + o[R_TBY] ** 2
        while j > 0 and out[j - 1, R_TBX] ** 2 + out[j - 1, R_TBY] ** 2 > d:
            for col in range(out.shape[1]):
                tmp = out[j, col]
                out[j, col] = out[j - 1, col]
                out[j - 1, col] = tmp
            j -= 1
        k += 1
    return k


@njit(cache=True)
def points_to_base(cand, pose, out):
    """Columns (x, y) of ``cand`` (m, >= 2), scanner frame -> rows of ``out`` (m, 2), base frame."""
    px, py, c, s = pose[0], pose[1], pose[2], pose[3]
    for i in range(cand.shape[0]):
        x = cand[i, 0]
        y = cand[i, 1]
        out[i, 0] = c * x - s * y + px
        out[i, 1] = s * x + c * y + py
    return 0
