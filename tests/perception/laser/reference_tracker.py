"""Plain-Python reference of the people tracker (``_track_kernels.track_update``).

The same algorithm as the compiled tracker, written with Python objects, ``math`` and
``scipy.optimize.linear_sum_assignment``, and an exact leg pairing by recursion over subsets
(:func:`pair_reference`); the tests hold the kernel to it on twin scenes.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from scipy.optimize import linear_sum_assignment

from safecobot.perception.laser import LaserConfig
from safecobot.perception.laser import _kernels as K

_BIG = 1e6
_SUPPORT = {"pair": 1.0, "merged": 0.8, "single": 0.6, "weak": 0.3, "coast": 0.3}
_CONF_GAIN = 0.3


def _in_shadow(cx, cy, hx, hy, rho) -> bool:
    rc, rh = math.hypot(cx, cy), math.hypot(hx, hy)
    return rh > rc and abs(cx * hy - cy * hx) / (rc * rh) < (rho / rc + rho / rh) * 1.5


def pair_reference(xy, max_pair: float) -> np.ndarray:
    """Partner of each leg (m,): the pairing (all d <= max_pair) with the most pairs, then the
    smallest total distance (maximises sum(m max_pair + max_pair - d))."""
    xy = np.asarray(xy, dtype=float)
    m = xy.shape[0]
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])

    @cache
    def best(mask: int):
        if mask == 0:
            return 0.0, ()
        i = (mask & -mask).bit_length() - 1
        rest = mask ^ (1 << i)
        value, pairs = best(rest)
        for j in range(i + 1, m):
            if (rest >> j) & 1 and d[i, j] <= max_pair:
                v, p = best(rest ^ (1 << j))
                v += m * max_pair + max_pair - d[i, j]
                if v > value:
                    value, pairs = v, p + ((i, j),)
        return value, pairs

    partner = np.full(m, -1, np.int64)
    for i, j in best((1 << m) - 1)[1]:
        partner[i], partner[j] = j, i
    return partner


class Track:
    """One person: constant-velocity Kalman filter on the torso (scanner frame, isotropic
    covariance) and the two legs' last positions (slots a and b)."""

    __slots__ = (
        "born",
        "confidence",
        "hits",
        "id",
        "la",
        "lb",
        "legs",
        "legs_seen",
        "misses",
        "p11",
        "p12",
        "p22",
        "sep",
        "t_seen",
        "vx",
        "vy",
        "x",
        "y",
    )

    def __init__(self, x: float, y: float, sigma: float, t: float, serial: int, la, lb) -> None:
        self.x, self.y, self.vx, self.vy = x, y, 0.0, 0.0
        self.p11, self.p12, self.p22 = sigma * sigma, 0.0, 1.0  # velocity prior: 1 m/s 1-sigma
        self.hits, self.misses, self.t_seen, self.born, self.id = 1, 0, t, serial, 0
        self.confidence = _CONF_GAIN
        self.legs: list = []  # leg centres (x, y) seen this scan (a merged blob: its centre)
        self.legs_seen = 0
        self.la, self.lb = list(la), list(lb)
        self.sep = math.hypot(la[0] - lb[0], la[1] - lb[1])  # leg distance when last seen both [m]

    def predict(self, dt: float, q: float) -> None:
        if dt <= 0.0:
            return
        dx, dy = self.vx * dt, self.vy * dt
        self.x += dx
        self.y += dy
        for leg in (self.la, self.lb):  # the legs move on with the torso (on average)
            leg[0] += dx
            leg[1] += dy
        p11, p12, p22 = self.p11, self.p12, self.p22
        self.p11 = p11 + 2.0 * dt * p12 + dt * dt * p22 + q * dt**3 / 3.0
        self.p12 = p12 + dt * p22 + q * dt * dt / 2.0
        self.p22 = p22 + q * dt

    def correct(self, zx: float, zy: float, sigma: float) -> None:
        ex, ey = zx - self.x, zy - self.y
        s = self.p11 + sigma * sigma
        e2 = ex * ex + ey * ey
        if e2 > 9.0 * s:  # beyond 3 sigma: inflate the noise (Huber-like), so one bad leg cannot fling the track
            s = e2 / 9.0
        k1, k2 = self.p11 / s, self.p12 / s
        self.x += k1 * ex
        self.y += k1 * ey
        self.vx += k2 * ex
        self.vy += k2 * ey
        p11, p12 = self.p11, self.p12
        self.p11 = (1.0 - k1) * p11
        self.p12 = (1.0 - k1) * p12
        self.p22 = self.p22 - k2 * p12


class ReferenceTracker:
    """The tracker of ``safecobot.perception.laser.people`` in plain Python (scipy's Hungarian).

    Parameters
    ----------
    config : LaserConfig
    """

    def __init__(self, config: LaserConfig = LaserConfig()) -> None:
        self.config = config
        self.tracks: list[Track] = []
        self.t: float | None = None
        self._serial = 0
        self._next_id = 1
        self._half_pair = 0.5 * config.max_pair_m
        self._radius = config.leg_radius_m

    def reset(self) -> None:
        """Forget every track (ids keep counting up)."""
        self.tracks = []
        self.t = None

    # ------------------------------------------------------------------ per-scan update
    def update(self, cand: np.ndarray, t: float) -> list[Track]:
        """Advance to time t [s] with the candidate table (m, N_COLS) (scanner frame); returns the
        tracks to report, unsorted."""
        cfg = self.config
        dt = 0.0 if self.t is None else t - self.t
        self.t = t
        tracks = self.tracks
        for tr in tracks:
            tr.predict(dt, cfg.accel_noise)
            tr.legs = []
        m = cand.shape[0]
        used = np.zeros(m, dtype=bool)
        slots: dict = {}
        if tracks and m:
            slots = self._assign(cand, used)
        for k, tr in enumerate(tracks):
            self._correct(tr, slots.get(k, {}), cand, used, t)
        if m:
            self._start_tracks(cand, used, t)
        return self._maintain(t)

    def _assign(self, cand: np.ndarray, used: np.ndarray) -> dict:
        """Legs to track slots, globally: {track index: {slot (0 = a, 1 = b): candidate row}}.

        Cost: distance from the candidate to the slot's predicted leg. Gates: ``gate_m`` (+ 2 sigma
        of the prediction) from the predicted torso and ``max_pair_m / 2`` (+ the same) from the
        slot's leg.
        """
        cfg = self.config
        xs = cand[:, K.C_X].tolist()
        ys = cand[:, K.C_Y].tolist()
        cols = []
        for tr in self.tracks:  # plain Python: a few legs and tracks, cheaper than numpy's overhead
            spread = 2.0 * math.sqrt(tr.p11)
            gate = min(cfg.gate_m + spread, 2.0 * cfg.gate_m)
            leg_gate = min(self._half_pair + spread, gate)
            tx, ty = tr.x, tr.y
            near = [math.hypot(x - tx, y - ty) <= gate for x, y in zip(xs, ys)]
            for lx, ly in (tr.la, tr.lb):
                col = []
                for x, y, ok in zip(xs, ys, near):
                    d = math.hypot(x - lx, y - ly)
                    col.append(d if ok and d <= leg_gate else _BIG)
                cols.append(col)
        cost = np.array(cols).T
        rows, cols = linear_sum_assignment(cost)
        out: dict = {}
        for r, c in zip(rows.tolist(), cols.tolist()):
            if cost[r, c] < _BIG:
                out.setdefault(c // 2, {})[c % 2] = r
                used[r] = True
        # pair completion: one leg taken, the other not explained by its shadow -> nearest free leg
        for k, tr in enumerate(self.tracks):
            slots = out.get(k, {})
            if len(slots) != 1:
                continue
            ((slot, i),) = slots.items()
            cx, cy = xs[i], ys[i]
            hx, hy = tr.lb if slot == 0 else tr.la
            if _in_shadow(cx, cy, hx, hy, self._radius):
                continue
            gate = 2.0 * min(cfg.gate_m + 2.0 * math.sqrt(tr.p11), 2.0 * cfg.gate_m)
            best, dbest = -1, cfg.max_pair_m
            for j in range(len(xs)):
                if used[j] or math.hypot(xs[j] - tr.x, ys[j] - tr.y) > gate:
                    continue
                d = math.hypot(xs[j] - cx, ys[j] - cy)
                if d <= dbest:
                    best, dbest = j, d
            if best >= 0:
                used[best] = True
                slots[1 - slot] = best
        return out

    def _correct(self, tr: Track, slots: dict, cand: np.ndarray, used: np.ndarray, t: float) -> None:
        cfg = self.config
        if not slots:
            tr.legs_seen = 0
            tr.misses += 1
            tr.confidence -= _CONF_GAIN * tr.confidence
            return
        if len(slots) == 2:
            a, b = slots[0], slots[1]
            ax, ay, bx, by = cand[a, K.C_X], cand[a, K.C_Y], cand[b, K.C_X], cand[b, K.C_Y]
            zx, zy = 0.5 * (ax + bx), 0.5 * (ay + by)  # eq. 3.14
            if int(cand[a, K.C_PARTNER]) == b:  # the two halves of one merged blob
                tr.correct(zx, zy, cfg.merged_sigma_m)
                tr.legs = [(zx, zy)]
                support, seen = "merged", 1
            else:
                tr.correct(zx, zy, cfg.pair_sigma_m)
                tr.legs = [(ax, ay), (bx, by)]
                tr.sep = math.hypot(ax - bx, ay - by)
                support, seen = "pair", 2
            tr.la, tr.lb = [ax, ay], [bx, by]
        else:
            ((slot, i),) = slots.items()
            cx, cy = cand[i, K.C_X], cand[i, K.C_Y]
            tr.legs = [(cx, cy)]
            other = tr.lb if slot == 0 else tr.la
            zx, zy, support = self._single(tr, cx, cy, other)
            if support == "single":
                tr.correct(zx, zy, cfg.single_sigma_m)
            elif support == "weak":
                tr.correct(zx, zy, cfg.weak_sigma_m)
            hidden = [2.0 * tr.x - cx, 2.0 * tr.y - cy]  # the unseen leg: mirrored about the torso
            tr.la, tr.lb = ([cx, cy], hidden) if slot == 0 else (hidden, [cx, cy])
            seen = 1
        tr.hits += 1
        tr.misses = 0
        tr.t_seen = t
        tr.legs_seen = seen
        tr.confidence += _CONF_GAIN * (_SUPPORT[support] - tr.confidence)

    def _single(self, tr: Track, cx: float, cy: float, other) -> tuple[float, float, str]:
        """Torso measurement from one leg at (cx, cy), the other leg's predicted position and the
        predicted torso."""
        rc = math.hypot(cx, cy)
        ux, uy = cx / rc, cy / rc
        hx, hy = other
        rho = self._radius
        if _in_shadow(cx, cy, hx, hy, rho):
            # in the seen leg's shadow; along the ray: the prediction for a walking person, half
            # the last leg separation for one standing (blended linearly in the speed)
            w = min(1.0, math.hypot(tr.vx, tr.vy) / self.config.walking_speed_mps)
            s = w * ((tr.x - cx) * ux + (tr.y - cy) * uy) + (1.0 - w) * 0.5 * tr.sep
            s = min(max(s, rho), self._half_pair)
            return cx + s * ux, cy + s * uy, "single"
        ex, ey = tr.x - cx, tr.y - cy
        e = math.hypot(ex, ey)
        reach = min(max(0.5 * tr.sep + 0.1, rho + 0.05), self._half_pair)
        if e > reach:
            ex, ey = ex * reach / e, ey * reach / e
            return cx + ex, cy + ey, "weak"
        return tr.x, tr.y, "coast"

    def _start_tracks(self, cand: np.ndarray, used: np.ndarray, t: float) -> None:
        cfg = self.config
        free = np.flatnonzero(~used)
        if free.size == 0:
            return
        starts = []
        if free.size >= 2:
            xy = np.ascontiguousarray(cand[free][:, [K.C_X, K.C_Y]])
            partner = pair_reference(xy, cfg.max_pair_m)
            for a, b in enumerate(partner.tolist()):
                if b > a:
                    ia, ib = int(free[a]), int(free[b])
                    mid = (0.5 * (xy[a, 0] + xy[b, 0]), 0.5 * (xy[a, 1] + xy[b, 1]))
                    if int(cand[ia, K.C_PARTNER]) == ib:
                        starts.append((mid[0], mid[1], cfg.merged_sigma_m, [mid], tuple(xy[a]), tuple(xy[b])))
                    else:
                        starts.append(
                            (mid[0], mid[1], cfg.pair_sigma_m, [tuple(xy[a]), tuple(xy[b])], tuple(xy[a]), tuple(xy[b]))
                        )
        for zx, zy, sigma, members, la, lb in starts:
            if any(math.hypot(tr.x - zx, tr.y - zy) < cfg.new_track_min_dist_m for tr in self.tracks):
                continue
            self._serial += 1
            tr = Track(zx, zy, sigma, t, self._serial, la, lb)
            tr.legs = members
            tr.legs_seen = len(members)
            self.tracks.append(tr)

    def _maintain(self, t: float) -> list[Track]:
        cfg = self.config
        keep = []
        for tr in self.tracks:
            if tr.id == 0:
                if tr.misses >= 2:
                    continue
                if tr.hits >= cfg.confirm_scans:
                    tr.id = self._next_id
                    self._next_id += 1
            elif t - tr.t_seen > cfg.max_coast_s:
                continue
            keep.append(tr)
        if len(keep) > 1:  # duplicates: keep the older of two tracks on the same person
            close = 4.0 * self._radius
            drop = set()
            for i, a in enumerate(keep):
                for b in keep[i + 1 :]:
                    if math.hypot(a.x - b.x, a.y - b.y) < close:
                        drop.add(id(b) if (a.id or 1e18, a.born) < (b.id or 1e18, b.born) else id(a))
            keep = [tr for tr in keep if id(tr) not in drop]
        self.tracks = keep
        return [tr for tr in keep if tr.id and (tr.legs_seen or cfg.report_coasting)]
