"""Leg candidates in one scan: foreground clusters, split at range minima, sized, centred.

Steps (the kernels of :mod:`._kernels`):

1. **Clusters.** Foreground beams (in front of the background, :mod:`.background`) are grouped
   into runs whose consecutive points lie at most ``segment_gap_m`` apart; up to
   ``max_hole_beams`` no-echo beams are bridged (dropouts), a background beam always breaks.
2. **Minima split** (the thesis' idea, sec. 3.2.1.4: legs are the minima of the range curve, found
   as the peaks of the mirrored curve). A cluster wider than one leg is split at the deepest
   ridge between two local minima of the smoothed range, recursively, as long as the ridge lies
   ``split_depth_m`` behind the minima: two legs side by side or one partly behind the other.
3. **Size** (ANSUR II radii at the mounting height, :func:`.config.leg_radius_range`). A piece with at
   least ``min_points`` points whose chord width lies in [``leg_width_min_m``,
   ``leg_width_max_m``] is a leg; a wider one that cannot be split, up to
   ``merged_width_max_m``, is two merged legs (feet together, skirts, coats),
   reported as its two angular halves (so two *people's* legs that touch are not taken for one
   person: the tracker decides whose each half is). A narrower piece (down to half the
   minimum) is a leg when exactly one side is hidden behind something nearer (the other leg).
4. **Centre.** Eq. 3.13, ``x = (cos th, sin th)(r + rho_l)`` at the minimum (th, r) of the
   smoothed curve, refined (``leg_centre="circle_fit"``, default) by a least-squares fit of a
   circle of radius rho_l to all the piece's points: it uses every point instead of one, is not
   pulled towards the scanner by the noise of a minimum, and copes with a leg half hidden
   behind the other. ``leg_centre="silhouette"`` (the default) takes the bearing from the
   cluster's edges instead: the beams that hit a leg are exactly those inside its silhouette,
   whatever the range noise, so the midpoint of the edges (or the free edge turned inwards by
   asin(rho_l / D) when the other edge is hidden) is a better bearing than the minimum or the
   fit, and the distance D along it is the known-radius range averaged over all points.

Not used: shape classifiers (leg_detector's 14 features, leg_tracker's random forest). With
20 mm noise on a 62 mm calf radius, shape says little; furniture is handled by the background.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._kernel_call import FLOAT, INT, INT_OUT1, OUT1, OUT2, VEC, Kernel
from ...errors import InputShapeError, InputTypeError
from . import _kernels as K
from ._validate import beam_angles, check_ranges, ranges_vector
from .background import BackgroundModel
from .config import LaserConfig

# ranges, cos, sin, gap, holes, labels, first, last (n,)
_SEGMENT = Kernel(K.segment, VEC, OUT1, OUT1, FLOAT, INT, INT_OUT1, INT_OUT1, INT_OUT1)
_AVERAGE = Kernel(K.moving_average, VEC, INT_OUT1, INT_OUT1, INT_OUT1, INT, OUT1)
_FOREGROUND = Kernel(K.foreground, OUT1, OUT1, FLOAT, FLOAT, OUT1)  # smoothed, background, clip, margin, out
# r_t, r_s, angles, cos, sin, labels, first, last, clusters, params, candidate table
_CANDIDATES = Kernel(K.leg_candidates, OUT1, OUT1, OUT1, OUT1, OUT1, INT_OUT1, INT_OUT1, INT_OUT1, INT, OUT1, OUT2)

KIND_LEG, KIND_MERGED = K.KIND_LEG, K.KIND_MERGED


@dataclass(frozen=True)
class LegCandidates:
    """Leg candidates of one scan, in the scanner frame.

    Attributes
    ----------
    xy : ndarray, shape (m, 2)
        Centres [m] (eq. 3.13, circle fit or silhouette, see ``LaserConfig.leg_centre``).
    kind : ndarray of int, shape (m,)
        :data:`KIND_LEG` (1) one leg, :data:`KIND_MERGED` (2) one half of a blob of two merged
        legs (such rows come in pairs, see ``partner``).
    n_points, first_beam, last_beam : ndarray of int, shape (m,)
        Points in the cluster piece and its beam index range.
    width : ndarray, shape (m,)
        Chord width [m].
    range_min, angle_min : ndarray, shape (m,)
        Smallest smoothed range [m] and its beam angle [rad] (the thesis' (r_i, th_i)).
    partner : ndarray of int, shape (m,)
        For a half of a merged blob, the row of the other half; -1 otherwise.
    """

    xy: np.ndarray
    kind: np.ndarray
    n_points: np.ndarray
    width: np.ndarray
    first_beam: np.ndarray
    last_beam: np.ndarray
    range_min: np.ndarray
    angle_min: np.ndarray
    partner: np.ndarray

    @classmethod
    def from_table(cls, table: np.ndarray) -> LegCandidates:
        """From rows of the kernel's candidate table (``_kernels.C_*`` columns)."""
        t = np.asarray(table)
        return cls(
            xy=t[:, [K.C_X, K.C_Y]].copy(),
            kind=t[:, K.C_KIND].astype(np.int64),
            n_points=t[:, K.C_NPTS].astype(np.int64),
            width=t[:, K.C_WIDTH].copy(),
            first_beam=t[:, K.C_FIRST].astype(np.int64),
            last_beam=t[:, K.C_LAST].astype(np.int64),
            range_min=t[:, K.C_RMIN].copy(),
            angle_min=t[:, K.C_THETA].copy(),
            partner=t[:, K.C_PARTNER].astype(np.int64),
        )

    def __len__(self) -> int:
        return self.xy.shape[0]


def find_legs(
    ranges_m, angles_rad, config: LaserConfig = LaserConfig(), background: BackgroundModel | None = None
) -> LegCandidates:
    """Leg candidates of a single scan (no temporal filter: one scan has no past).

    Parameters
    ----------
    ranges_m : array_like, shape (n,)
        Ranges [m], 0 = no echo (raw or already filtered).
    angles_rad : array_like, shape (n,)
        Beam angles in the scanner frame [rad], strictly increasing.
    config : LaserConfig
        Clipping, eq. 3.12 window, segmentation, background margin and leg sizes.
    background : BackgroundModel, optional
        Static background; none: everything within ``clip_m`` is foreground.
    """
    if not isinstance(config, LaserConfig):
        raise InputTypeError(f"config must be a LaserConfig, got {type(config).__name__}")
    if background is not None and not isinstance(background, BackgroundModel):
        raise InputTypeError(f"background must be a BackgroundModel or None, got {type(background).__name__}")
    a = beam_angles(angles_rad)
    n = a.shape[0]
    r = ranges_vector(ranges_m, n)
    check_ranges(r)
    bg = BackgroundModel.empty(n) if background is None else background
    if bg.n != n:
        raise InputShapeError(f"background has {bg.n} beams but the scan has {n}")
    params = config.packed(float((a[-1] - a[0]) / (n - 1)))
    cosa, sina = np.cos(a), np.sin(a)
    r_t = np.minimum(r, config.clip_m)
    ints = [np.empty(n, np.int64) for _ in range(6)]
    r_s, r_fg = np.empty(n), np.empty(n)
    _SEGMENT.entry(r_t, cosa, sina, config.segment_gap_m, config.max_hole_beams, ints[0], ints[1], ints[2])
    _AVERAGE.entry(r_t, ints[0], ints[1], ints[2], config.n_average, r_s)
    _FOREGROUND.entry(r_s, bg.dilated, config.clip_m, config.background_margin_m, r_fg)
    ncl = _SEGMENT.entry(r_fg, cosa, sina, config.segment_gap_m, config.max_hole_beams, ints[3], ints[4], ints[5])
    cand = np.empty((K.MAX_CANDIDATES, K.N_COLS))
    nc = _CANDIDATES.entry(r_t, r_s, a, cosa, sina, ints[3], ints[4], ints[5], ncl, params, cand)
    return LegCandidates.from_table(cand[:nc])
