"""Plain-numpy references of the laser kernels (``safecobot.perception.laser._kernels``), and an
analytic scan of circles for exact tests.

Written for clarity, not speed: vectorised numpy where the stage is a per-beam formula, plain
loops over numpy arrays where it is sequential (segmentation, cluster splitting), scipy's
least squares for the circle fit.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.optimize import least_squares


# ------------------------------------------------------------------------------ synthetic scans
def circle_scan(angles, centres, radii, noise=0.0, rng=None, far=0.0):
    """Ranges (n,) of beams from the origin at ``angles`` against circles (k, 2) of ``radii``:
    the nearest intersection, ``far`` where a beam meets none, plus Gaussian noise on hits."""
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    r = np.full(angles.shape[0], np.inf)
    for c, rho in zip(np.atleast_2d(centres), np.atleast_1d(radii)):
        b = u @ c
        disc = b * b - (c @ c - rho * rho)
        hit = (disc >= 0.0) & (b > 0.0)
        t = b - np.sqrt(np.where(hit, disc, 0.0))
        r = np.where(hit & (t < r), t, r)
    hit = np.isfinite(r)
    if noise and rng is not None:
        r = np.where(hit, r + rng.normal(0.0, noise, r.shape), r)
    return np.where(hit, r, far)


# ------------------------------------------------------------------------------ filters
def temporal_lpf(meas, clip, alpha, reset, hold, state, age):
    """Eq. 3.11 with no-echo handling; returns (out, new state, new age, n_valid)."""
    v = np.minimum(meas, clip)
    echo = v > 0.0
    blend = echo & (state > 0.0) & (age <= hold) & (np.abs(v - state) <= reset)
    new_state = np.where(blend, alpha * v + (1.0 - alpha) * state, np.where(echo, v, state))
    new_age = np.where(echo, 0.0, age + 1.0)
    return np.where(echo, new_state, 0.0), new_state, new_age, int(echo.sum())


def segment(r, angles, gap, holes):
    """Segment labels (n,) (-1 outside), vectorised over consecutive echoes."""
    labels = np.full(r.shape[0], -1)
    idx = np.flatnonzero(r > 0.0)
    if idx.size == 0:
        return labels, 0
    p = np.column_stack([r * np.cos(angles), r * np.sin(angles)])
    neg = np.concatenate([[0], np.cumsum(r < 0.0)])  # breaks before each beam
    a, b = idx[:-1], idx[1:]
    join = (b - a - 1 <= holes) & (neg[b] - neg[a + 1] == 0) & (np.linalg.norm(p[b] - p[a], axis=1) <= gap)
    lab = np.concatenate([[0], np.cumsum(~join)])
    labels[idx] = lab
    return labels, int(lab[-1]) + 1


def moving_average(r, labels, n_avg):
    """Eq. 3.12 centred, inside segments, window shrinking symmetrically at the ends."""
    out = np.zeros_like(r)
    h = n_avg // 2
    for i in np.flatnonzero(labels >= 0):
        members = np.flatnonzero(labels == labels[i])
        hh = min(h, i - members[0], members[-1] - i)
        w = np.arange(i - hh, i + hh + 1)
        w = w[labels[w] == labels[i]]
        out[i] = r[w].mean()
    return out


# ------------------------------------------------------------------------------ background
def learn_background(scans, min_fraction):
    s = np.where(scans > 0.0, scans, np.nan)
    count = np.sum(scans > 0.0, axis=0)
    med = np.full(scans.shape[1], np.nan)
    some = count > 0
    med[some] = np.nanmedian(s[:, some], axis=0)
    return np.where((count == 0) | (count < min_fraction * scans.shape[0]), np.inf, med)


def dilate_min(b, w):
    pad = np.concatenate([np.full(w, np.inf), b, np.full(w, np.inf)])
    return np.lib.stride_tricks.sliding_window_view(pad, 2 * w + 1).min(axis=1)


def foreground(r_s, bg, clip, margin):
    lim = np.minimum(bg, clip) - margin
    return np.where(r_s <= 0.0, 0.0, np.where(r_s < lim, r_s, -1.0))


# ------------------------------------------------------------------------------ legs
def _points(r, angles):
    return np.column_stack([r * np.cos(angles), r * np.sin(angles)])


def find_split(r_s, sel, radius, dtheta, depth_min):
    """Beam of the deepest ridge between consecutive local minima over beams ``sel``, or -1."""
    a, b = sel[0], sel[-1]
    minima = []
    for j in sel:
        v = r_s[j]
        w = int(math.ceil(0.5 * radius / (v * dtheta)))
        win = sel[(sel >= max(a, j - w)) & (sel <= min(b, j + w))]
        if np.any((r_s[win] < v) | ((r_s[win] == v) & (win < j))):
            continue
        minima.append(j)
    best, best_depth = -1, depth_min
    for m0, m1 in itertools.pairwise(minima):
        between = sel[(sel > m0) & (sel < m1)]
        if between.size == 0:
            continue
        k = between[np.argmax(r_s[between])]
        depth = r_s[k] - max(r_s[m0], r_s[m1])
        if depth >= best_depth:
            best, best_depth = k, depth
    return best


def side_occluded(r_s, edge, step, holes):
    j = edge + step
    k = 0
    while 0 <= j < r_s.shape[0] and r_s[j] == 0.0 and k < holes:
        j += step
        k += 1
    if j < 0 or j >= r_s.shape[0]:
        return False
    return 0.0 < r_s[j] < r_s[edge]


def range_along(r_t, angles, sel, radius, beta):
    phi = angles[sel] - beta
    q = radius**2 - (r_t[sel] * np.sin(phi)) ** 2
    return float(np.mean(r_t[sel] * np.cos(phi) + np.sqrt(np.maximum(q, 0.0))))


def fit_circle(r_t, angles, sel, radius, c0):
    """Known-radius least-squares circle (scipy), with the kernel's fall-back rules."""
    p = _points(r_t[sel], angles[sel])
    if sel.size < 2:
        return c0
    res = least_squares(lambda c: np.linalg.norm(p - c, axis=1) - radius, c0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    c = res.x
    if np.linalg.norm(c) <= r_t[sel].min() or np.linalg.norm(c - c0) > radius:
        return c0
    return c


def leg_centre(r_t, r_s, angles, sel, radius, dtheta, holes, cut_l, cut_r, method):
    m = sel[np.argmin(r_s[sel])]
    c0 = (r_s[m] + radius) * np.array([math.cos(angles[m]), math.sin(angles[m])])
    if method == "minimum":
        return c0, r_s[m], angles[m]
    if method == "circle_fit":
        return fit_circle(r_t, angles, sel, radius, c0), r_s[m], angles[m]
    i0, i1 = sel[0], sel[-1]
    lo = cut_l or side_occluded(r_s, i0, -1, holes)
    hi = cut_r or side_occluded(r_s, i1, 1, holes)
    if lo and hi:
        return fit_circle(r_t, angles, sel, radius, c0), r_s[m], angles[m]
    th_lo, th_hi = angles[i0] - 0.5 * dtheta, angles[i1] + 0.5 * dtheta
    if not lo and not hi:
        beta = 0.5 * (th_lo + th_hi)
        d = range_along(r_t, angles, sel, radius, beta)
    else:
        d = r_s[sel].min() + radius
        for _ in range(3):
            half = math.asin(min(1.0, radius / d))
            beta = th_lo + half if hi else th_hi - half
            d = range_along(r_t, angles, sel, radius, beta)
    return d * np.array([math.cos(beta), math.sin(beta)]), r_s[m], angles[m]


def leg_candidates(r_t, r_s, angles, labels, ncl, cfg, dtheta):
    """Rows (x, y, kind, npts, width, first, last, rmin, theta, partner) like the kernel's table."""
    rows = []
    radius, wmin, wmax, wmerged = cfg.leg_radius_m, cfg.leg_width_min_m, cfg.leg_width_max_m, cfg.merged_width_max_m
    holes, method = cfg.max_hole_beams, cfg.leg_centre

    def width_of(sel):
        p = _points(r_s[[sel[0], sel[-1]]], angles[[sel[0], sel[-1]]])
        return float(np.linalg.norm(p[1] - p[0]))

    for lab in range(ncl):
        members = np.flatnonzero(labels == lab)
        stack = [(members[0], members[-1], False, False)]
        while stack:
            a, b, cl, cr = stack.pop()
            sel = members[(members >= a) & (members <= b)]
            if sel.size < cfg.min_points:
                continue
            i0, i1 = sel[0], sel[-1]
            width = width_of(sel)
            if width > wmax:
                k = find_split(r_s, sel, radius, dtheta, cfg.split_depth_m)
                if k >= 0:
                    stack.append((i0, k - 1, cl, True))
                    stack.append((k + 1, i1, True, cr))
                    continue
                if width > wmerged:
                    continue
                mid = 0.5 * (angles[i0] + angles[i1])
                km = sel[angles[sel] <= mid].max()
                halves = [(sel[sel <= km], cl, True), (sel[sel > km], True, cr)]
                first = len(rows)
                for h, hl, hr in halves:
                    c, rm, th = leg_centre(r_t, r_s, angles, h, radius, dtheta, holes, hl, hr, method)
                    rows.append([c[0], c[1], 2, h.size, width_of(h), h[0], h[-1], rm, th, -1])
                rows[first][9], rows[first + 1][9] = first + 1, first
                continue
            if width < wmin:
                lo = cl or side_occluded(r_s, i0, -1, holes)
                hi = cr or side_occluded(r_s, i1, 1, holes)
                if lo == hi or width < 0.5 * wmin:
                    continue
            c, rm, th = leg_centre(r_t, r_s, angles, sel, radius, dtheta, holes, cl, cr, method)
            rows.append([c[0], c[1], 1, sel.size, width, i0, i1, rm, th, -1])
    return np.array(rows, dtype=float).reshape(-1, 10)


def scan_candidates(meas, angles, cfg, bg, state, age):
    """The whole per-scan kernel chain; returns (table, r_t, r_s, fg, n_valid, n_fg, state, age)."""
    n = angles.shape[0]
    r_t, state, age, n_valid = temporal_lpf(
        meas, cfg.clip_m, cfg.alpha, cfg.lpf_reset_m, cfg.lpf_hold_scans, state, age
    )
    labels, _ = segment(r_t, angles, cfg.segment_gap_m, cfg.max_hole_beams)
    r_s = moving_average(r_t, labels, cfg.n_average)
    fg = foreground(r_s, bg, cfg.clip_m, cfg.background_margin_m)
    labels2, ncl = segment(fg, angles, cfg.segment_gap_m, cfg.max_hole_beams)
    dtheta = (angles[-1] - angles[0]) / (n - 1)
    table = leg_candidates(r_t, r_s, angles, labels2, ncl, cfg, dtheta)
    return table, r_t, r_s, fg, n_valid, int((fg > 0).sum()), state, age
