"""People from legs: pairing (eq. 3.14), tracking across scans, occlusion handling.

**Torso.** A person's torso on the floor is the midpoint of the two legs (eq. 3.14). Each track
also remembers where its two legs were (slots a and b); when only one leg is seen (one hidden
behind the other, or merged with it) the torso comes from the track:

- *one leg hidden behind the other* (the other slot's predicted leg lies in the seen leg c's
  shadow, as seen from the scanner): the hidden leg is on the ray from the scanner through c,
  behind c, so the torso is on that ray, between one leg radius and ``max_pair_m / 2`` behind c
  (measurement noise ``single_sigma_m``). How far behind: the predicted torso's distance for a
  person walking at ``walking_speed_mps`` or faster, half the legs' last separation for one
  standing still (linear blend in between). A walking person's torso moves on while the stance
  leg stays; a person standing side-on keeps the legs' spacing, and a velocity estimate is not
  to be trusted along a ray that shows nothing of the torso;
- *one leg missing otherwise* (hidden by another person or object, dropouts, too few points):
  the prediction stands (a measurement that only repeated it would shrink the covariance without
  information), unless it has drifted farther from the seen leg than a torso can be from its leg
  (half the legs' last separation + 0.1 m, at most ``max_pair_m / 2``); then the nearest point at
  that distance is a weak measurement (``weak_sigma_m``);
- *two legs merged into one blob*: :mod:`.legs` reports the blob's two halves (``KIND_MERGED``);
  when one track takes both, its torso is their midpoint (``merged_sigma_m``, ``legs_seen`` 1);
  when two tracks take one each (two people's legs touching), each half is one of their legs.

The unseen leg's slot is then set to the mirror of the seen leg about the updated torso.

**Tracking.** One constant-velocity Kalman filter per person on the torso (state x, y, vx, vy;
white-acceleration noise ``accel_noise``; the same covariance for x and y, because every noise
model is isotropic; innovations beyond 3 sigma are down-weighted to 3 sigma). Each scan:

1. predict every track, and its two leg slots with it, to the scan time;
2. assign legs to the tracks' leg slots **globally** (Hungarian method): the cost is the
   distance from the leg to the slot's predicted leg, gated at ``max_pair_m / 2`` from the slot
   and ``gate_m`` from the predicted torso (both + 2 sigma of the prediction);
   then a track that got one leg whose partner is not explained by that leg's shadow takes the
   nearest free leg within ``max_pair_m`` of it (and twice the torso gate): a track that drifted
   while coasting is pulled back as soon as both legs show again;
3. update each track with its torso measurement (pair, single, blob) or let it coast;
4. pair the legs no track took, globally (:func:`pair_legs`: the most pairs within ``max_pair_m``,
   then the shortest), and start a tentative track at each pair that is at least
   ``new_track_min_dist_m`` from every track; a single leg never starts a person;
5. confirm a track after ``confirm_scans`` updates (it then gets the next public id, 1, 2, ...),
   drop a tentative track after two scans without legs, a confirmed one after ``max_coast_s``
   without legs, and the younger of two tracks closer than four leg radii.

A missed scan (a longer ``dt``) simply predicts further; a person hidden for up to ``max_coast_s``
keeps their id. Confidence is an exponential average (weight 0.3) of how well each scan
supported the track: 1 pair, 0.8 blob, 0.6 one leg hidden behind the other, 0.3 one leg
otherwise, 0 none.

All of a scan's tracking is one compiled call (:func:`._track_kernels.track_update`) on a track
table; ``tests/perception/laser/reference_tracker.py`` is the same algorithm in plain Python
with ``scipy.optimize.linear_sum_assignment``, and the tests hold the two together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._checks import as_float_array, finite_scalar
from ..._kernel_call import FLOAT, INT_OUT1, OUT1, OUT2, Kernel
from ...errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError
from . import _kernels as K
from . import _track_kernels as T
from .config import LaserConfig

_PAIR_LEGS = Kernel(K.pair_legs, OUT2, FLOAT, INT_OUT1)  # legs (m, 2), max_pair_m, partner (m,)
#: One scan's tracking: candidate table (m, N_COLS), t, tracker parameters, track table, scalars.
TRACK = Kernel(T.track_update, OUT2, FLOAT, OUT1, OUT2, OUT1)


def pair_legs(xy, max_pair_m: float = 0.8) -> np.ndarray:
    """Global pairing of leg centres (m, 2) [m]: partner index per leg (m,), -1 if unpaired.

    Among pairings whose pairs are all at most ``max_pair_m`` apart: the most pairs, then the
    smallest total distance (not greedy: four legs in a row 0.7, 0.5, 0.7 m apart give two pairs).
    Exact (dynamic programming over subsets) up to 14 legs, greedy by increasing distance beyond.
    """
    p = np.ascontiguousarray(as_float_array(xy, "xy"))
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputShapeError(f"xy must have shape (m, 2), got {p.shape}")
    if not np.isfinite(p).all():
        raise NonFiniteError("xy holds NaN or infinite values")
    max_pair = finite_scalar(max_pair_m, "max_pair_m")
    if not max_pair > 0.0:
        raise InputValueError(f"max_pair_m must be > 0 m, got {max_pair_m}")
    partner = np.empty(p.shape[0], np.int64)
    _PAIR_LEGS.entry(p, max_pair, partner)
    return partner


@dataclass(frozen=True)
class PersonDetection:
    """One person seen by the laser scanner.

    Attributes
    ----------
    track_id : int
        Stable across scans (1, 2, ... in order of confirmation; never reused).
    torso_xy : ndarray, shape (2,)
        Torso axis on the floor in the robot base frame [m] (eqs. 3.13, 3.14, 3.20), filtered.
    torso_xy_scanner : ndarray, shape (2,)
        The same in the scanner frame [m].
    legs_xy : ndarray, shape (k, 2)
        Leg centres seen in this scan, base frame [m]: k = 2 (both), 1 (one leg, or a merged blob
        of both), 0 (coasting: no leg this scan).
    legs_seen : int
        2, 1 (one hidden behind the other, merged, or missing; the torso then comes from the
        track, see the module notes) or 0 (coasting on the motion model).
    confidence : float
        0..1, exponential average of the support of recent scans.
    velocity_xy : ndarray, shape (2,)
        Torso velocity in the base frame [m/s] (constant-velocity filter).
    """

    track_id: int
    torso_xy: np.ndarray
    torso_xy_scanner: np.ndarray
    legs_xy: np.ndarray
    legs_seen: int
    confidence: float
    velocity_xy: np.ndarray


class PeopleTracker:
    """People tracks from per-scan leg candidates (see the module notes).

    The whole per-scan step is one compiled call (:func:`._track_kernels.track_update`) on a
    track table; this class holds the table and reads the people out of it.

    Parameters
    ----------
    config : LaserConfig
    """

    def __init__(self, config: LaserConfig = LaserConfig()) -> None:
        if not isinstance(config, LaserConfig):
            raise InputTypeError(f"config must be a LaserConfig, got {type(config).__name__}")
        self.config = config
        self.params = config.tracker_packed()
        self.table = np.zeros((T.MAX_TRACKS, T.N_TCOLS))
        self.state = np.zeros(T.N_SCALARS)
        self.state[T.S_NEXT_ID] = 1.0
        self.n = 0

    def reset(self) -> None:
        """Forget every track (ids keep counting up)."""
        self.table[:] = 0.0
        self.state[T.S_N] = self.state[T.S_T] = self.state[T.S_HAS_T] = 0.0
        self.n = 0

    @property
    def tracks(self) -> np.ndarray:
        """The live rows of the track table (n, N_TCOLS) (scanner frame; ``_track_kernels.T_*``),
        tentative ones (``T_ID`` 0) included. A copy."""
        return self.table[: self.n].copy()

    def update(self, cand: np.ndarray, t: float) -> list[int]:
        """Advance to time t [s] with the candidate table (m, N_COLS) (scanner frame, C-contiguous
        rows of ``_kernels.N_COLS`` columns); returns the table rows of the people to report."""
        cand = np.ascontiguousarray(as_float_array(cand, "cand"))
        if cand.ndim != 2 or cand.shape[1] != K.N_COLS:
            raise InputShapeError(f"cand must have shape (m, {K.N_COLS}) (the leg-candidate table), got {cand.shape}")
        if not np.isfinite(cand).all():
            raise NonFiniteError("cand holds NaN or infinite values")
        n = self.n = TRACK.entry(cand, finite_scalar(t, "t"), self.params, self.table, self.state)
        tab = self.table
        coasting = self.config.report_coasting
        return [k for k in range(n) if tab[k, T.T_ID] > 0.0 and (coasting or tab[k, T.T_SEEN] > 0.0)]
