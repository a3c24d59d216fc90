"""The laser people detector: one scan in, people with stable ids out (thesis sec. 3.2.1).

``LaserPipeline.process(ranges_m, t)`` runs, per scan:

1. range check, clipping to ``clip_m`` and the temporal low-pass, eq. 3.11 (:mod:`.filters`);
2. the spatial moving average, eq. 3.12, inside range segments (:mod:`.filters`);
3. the background test against the learned static background (:mod:`.background`);
4. foreground clusters, minima split, leg sizes and leg centres, eq. 3.13 (:mod:`.legs`);
5. legs to people and tracking, eq. 3.14 (:mod:`.people`);
6. the scanner frame to the robot base frame, eq. 3.20 with a heading (:mod:`.mounting`).

Steps 1-4 are one compiled call (:func:`._kernels.process_scan`), step 5 another
(:func:`._track_kernels.track_update`), step 6 a third that also sorts the people
(:func:`._track_kernels.report_people`); Python only checks the inputs and builds the result
objects. Pure computation: numpy and Numba; no sockets, no MuJoCo. The same object runs on the
twin's :class:`~safecobot.sim.LaserScan` and on a real TiM's scans. The beams are taken as
evenly spaced (as a TiM's are): their mean spacing sets the silhouette edges.
Not a certified safety function (the TiM5xx is not a safety-rated sensor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._kernel_call import BOOL, INT, INT_OUT1, OUT1, OUT2, VEC, Kernel
from ...errors import InputShapeError, InputTypeError
from . import _kernels as K
from . import _track_kernels as T
from ._validate import beam_angles, raise_for_ranges, ranges_vector, scan_time
from .background import BackgroundModel
from .config import LaserConfig
from .legs import LegCandidates
from .mounting import ScannerMount
from .people import TRACK, PeopleTracker, PersonDetection

# ranges (any stride), angles, cos, sin, background, params, filter state and age, r_t, r_s, r_fg (n,),
# labels, first, last of the surface segments and of the foreground clusters (n,) int, candidates (MAX, N_COLS)
_PROCESS = Kernel(
    K.process_scan,
    VEC,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    OUT1,
    INT_OUT1,
    INT_OUT1,
    INT_OUT1,
    INT_OUT1,
    INT_OUT1,
    INT_OUT1,
    OUT2,
)
_REPORT = Kernel(T.report_people, OUT2, INT, BOOL, OUT1, OUT2)  # tracks, n, coasting, pose, out (n, N_RCOLS)
_TO_BASE = Kernel(T.points_to_base, OUT2, OUT1, OUT2)  # candidates (m, N_COLS), pose, out (m, 2)
_NO_LEGS = np.zeros((0, 2))
_NO_LEGS.setflags(write=False)


@dataclass(frozen=True)
class LaserDetections:
    """What one scan showed.

    Attributes
    ----------
    time : float
        Scan time [s] (as given to :meth:`LaserPipeline.process`).
    people : tuple of PersonDetection
        Confirmed people, nearest to the robot base's z axis first; empty when nobody is there.
    n_valid_beams : int
        Beams with an echo in this scan.
    n_foreground_beams : int
        Beams in front of the background (after filtering).
    legs_xy : ndarray, shape (m, 2)
        Every leg candidate of this scan (merged blobs included), base frame [m].
    """

    time: float
    people: tuple[PersonDetection, ...]
    n_valid_beams: int
    n_foreground_beams: int
    legs_xy: np.ndarray


class LaserPipeline:
    """Laser people detector for one scanner.

    Parameters
    ----------
    angles_rad : array_like, shape (n,)
        Beam angles in the scanner frame [rad], strictly increasing (counter-clockwise, x along
        the middle beam): ``LaserScan.angles`` of the twin, ``TimScan.angles_rad`` of a TiM.
    config : LaserConfig
    scanner_in_base : (x, y, yaw)
        Scanner origin [m] and heading [rad] in the robot base frame (eq. 3.20 generalised).

    Raises
    ------
    InputTypeError, InputShapeError, NonFiniteError, ScanValueError
        Bad angles or pose.
    """

    def __init__(self, angles_rad, config: LaserConfig = LaserConfig(), scanner_in_base=(0.0, 0.0, 0.0)) -> None:
        if not isinstance(config, LaserConfig):
            raise InputTypeError(f"config must be a LaserConfig, got {type(config).__name__}")
        self.config = config
        self.angles = beam_angles(angles_rad)
        self.mount = ScannerMount.from_pose(scanner_in_base)
        n = self.n_beams = self.angles.shape[0]
        self._params = config.packed(float((self.angles[-1] - self.angles[0]) / (n - 1)))
        self._cos = np.cos(self.angles)
        self._sin = np.sin(self.angles)
        self._background = BackgroundModel.empty(n)
        self._bg = np.ascontiguousarray(self._background.dilated)
        self._state = np.zeros(n)
        self._age = np.zeros(n)
        self._r_t, self._r_s, self._r_fg = np.zeros(n), np.zeros(n), np.zeros(n)
        self._ints = tuple(np.zeros(n, np.int64) for _ in range(6))
        self._cand = np.zeros((K.MAX_CANDIDATES, K.N_COLS))
        self._ncand = 0
        self.tracker = PeopleTracker(config)
        self._t: float | None = None
        m = self.mount
        self._pose = np.array((m.x, m.y, math.cos(m.yaw), math.sin(m.yaw)))

    # ------------------------------------------------------------------ background
    def learn_background(self, scans) -> BackgroundModel:
        """Learn the static background from scans (k, n) [m] of the empty cell (0 = no echo).

        Returns the model (also kept as :attr:`background`). Raises InputShapeError,
        NonFiniteError or ScanValueError for bad scans.
        """
        c = self.config
        self.background = BackgroundModel.learn(
            scans, c.background_min_echo_fraction, c.background_dilate_beams, n_beams=self.n_beams
        )
        return self._background

    @property
    def background(self) -> BackgroundModel:
        """The static background (a :class:`BackgroundModel`; ``.ranges_m`` is the array, +inf = none)."""
        return self._background

    @background.setter
    def background(self, value) -> None:
        if value is None:
            model = BackgroundModel.empty(self.n_beams)
        elif isinstance(value, BackgroundModel):
            model = value
        else:
            model = BackgroundModel(value, self.config.background_dilate_beams)
        if model.n != self.n_beams:
            raise InputShapeError(f"background has {model.n} beams, the scanner {self.n_beams}")
        self._background = model
        self._bg = np.ascontiguousarray(model.dilated)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the filter state and every track (the background stays)."""
        self._state[:] = 0.0
        self._age[:] = 0.0
        self.tracker.reset()
        self._t = None

    @property
    def filtered_ranges(self) -> np.ndarray:
        """Ranges of the last scan after clipping and eq. 3.11 (n,) [m], 0 = unknown."""
        return self._r_t.copy()

    @property
    def smoothed_ranges(self) -> np.ndarray:
        """Ranges of the last scan after eq. 3.12 (n,) [m], 0 = unknown."""
        return self._r_s.copy()

    @property
    def foreground(self) -> np.ndarray:
        """Boolean mask (n,) of the last scan's foreground beams."""
        return self._r_fg > 0.0

    @property
    def candidates(self) -> LegCandidates:
        """Leg candidates of the last scan (scanner frame)."""
        return LegCandidates.from_table(self._cand[: self._ncand])

    @property
    def candidate_table(self) -> np.ndarray:
        """The last scan's raw candidate table (m, ``_kernels.N_COLS``), scanner frame; a copy."""
        return self._cand[: self._ncand].copy()

    # ------------------------------------------------------------------ per scan
    def process(self, ranges_m, t) -> LaserDetections:
        """One scan (n,) [m] (0 = no echo) taken at time t [s] -> :class:`LaserDetections`.

        Raises
        ------
        InputTypeError, InputShapeError
            Not numeric, or not one range per beam.
        NonFiniteError
            NaN or infinite range or time.
        ScanValueError
            A negative range, or t not later than the previous scan's.
        """
        r = ranges_vector(ranges_m, self.n_beams)
        t = scan_time(t, self._t)
        if self._t is not None and t - self._t > self.config.lpf_reset_gap_s:
            self._state[:] = 0.0
            self._age[:] = 0.0
        i = self._ints
        st, count, n_valid, n_fg = _PROCESS.entry(
            r,
            self.angles,
            self._cos,
            self._sin,
            self._bg,
            self._params,
            self._state,
            self._age,
            self._r_t,
            self._r_s,
            self._r_fg,
            i[0],
            i[1],
            i[2],
            i[3],
            i[4],
            i[5],
            self._cand,
        )
        if st:
            raise_for_ranges(st, count, r)
        self._t = t
        self._ncand = count
        cand = self._cand[:count]
        tracker = self.tracker
        n = tracker.n = TRACK.entry(cand, t, tracker.params, tracker.table, tracker.state)
        if count:
            legs = np.empty((count, 2))
            _TO_BASE.entry(cand, self._pose, legs)
            legs.setflags(write=False)
        else:
            legs = _NO_LEGS
        people: tuple = ()
        if n:
            out = np.empty((n, T.N_RCOLS))
            k = _REPORT.entry(tracker.table, n, self.config.report_coasting, self._pose, out)
            out.setflags(write=False)  # the people's arrays are views of it
            if k:
                people = tuple(
                    [
                        PersonDetection(
                            int(o[T.R_ID]),
                            o[T.R_TBX : T.R_TBY + 1],
                            o[T.R_TSX : T.R_TSY + 1],
                            o[T.R_L1X : T.R_L1X + 2 * int(o[T.R_NL])].reshape(-1, 2),
                            int(o[T.R_SEEN]),
                            float(o[T.R_CONF]),
                            o[T.R_VX : T.R_VY + 1],
                        )
                        for o in out[:k]
                    ]
                )
        return LaserDetections(t, people, n_valid, n_fg, legs)


__all__ = ["LaserPipeline", "LaserDetections"]
