"""Parameters of the laser people detector (:class:`LaserConfig`) and the leg sizes behind them.

Every parameter carries its unit and where it comes from: a thesis equation (sec. 3.2.1,
eqs. 3.11-3.14, 3.20), a fact of the sensor (the TiM5xx data sheet), of leg detection (the ROS
``leg_detector`` and ``leg_tracker`` packages), of anthropometry (ANSUR II,
:mod:`safecobot.perception.anthropometry`) or a tuning on the twin (``tests/perception/laser``). The defaults are for a
TiM561/571 (811 beams, 0.333 deg, 20 mm noise) at calf height, 0.30 m above the floor, as in the
twin's default :class:`~safecobot.sim.ScannerConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ...errors import ConfigurationError, InputValueError
from ..anthropometry import body_dimensions
from . import _kernels as K
from . import _track_kernels as T

#: Leg centre estimators: the thesis' minimum (eq. 3.13) or a known-radius circle fit.
LEG_CENTRE_METHODS = {"minimum": K.METHOD_MINIMUM, "circle_fit": K.METHOD_CIRCLE, "silhouette": K.METHOD_SILHOUETTE}
#: Lowest and highest supported scan-plane height [m] (ankle to just above the knee).
MOUNTING_RANGE = (0.05, 0.75)
#: Spec §6 "lower thigh (above knee)" radii [m]: women P5, men P50, men P95.
_LOWER_THIGH_RADII = (0.055, 0.065, 0.074)


def leg_radius_range(mounting_height_m: float) -> tuple[float, float, float]:
    """Leg cross-section radii at a scan-plane height: (smallest, typical, largest) [m].

    From the ANSUR II capsule radii (via
    :func:`~safecobot.perception.body_dimensions`): women P5 (smallest), men P50 (typical, the
    thesis' rho_l of eq. 3.13) and men P95 (largest) of the ankle below 0.15 m, of the calf from
    0.15 m to 0.50 m (the ANSUR tibial height, i.e. the knee, is 0.40-0.51 m), and of the lower
    thigh above it (ANSUR II lower-thigh circumference / 2 pi).

    Raises
    ------
    InputValueError
        For a height outside :data:`MOUNTING_RANGE` (feet and floor below; thighs, hands and the
        robot table above).
    """
    h = float(mounting_height_m)
    lo, hi = MOUNTING_RANGE
    if not (math.isfinite(h) and lo <= h <= hi):
        raise InputValueError(f"mounting_height_m must lie in [{lo}, {hi}] m (ankle to above the knee), got {h}")
    small, typical, large = body_dimensions(5, "female"), body_dimensions(50, "male"), body_dimensions(95, "male")
    if h < 0.15:
        return small.ankle_radius, typical.ankle_radius, large.ankle_radius
    if h <= 0.50:
        return small.calf_radius, typical.calf_radius, large.calf_radius
    return _LOWER_THIGH_RADII


@dataclass(frozen=True)
class LaserConfig:
    """Parameters of :class:`~safecobot.perception.laser.LaserPipeline` (frozen, validated).

    Filtering (thesis sec. 3.2.1.1-3.2.1.3)
    ---------------------------------------
    alpha : float
        Eq. 3.11 weight of the new reading, ``r = alpha r_meas + (1 - alpha) r_prev``, in (0, 1];
        1 switches the filter off. Default 0.7 (tuned on the twin with ``lpf_reset_m``: a beam on
        a surface moving along it lags by ``(1 - alpha) / alpha`` scans; alpha 0.6 with a 0.10 m
        reset nearly doubled the torso error of a radial walk).
    lpf_reset_m : float
        [m] A reading that differs from the beam's filtered value by more restarts the filter at
        the reading instead of averaging (a leg entering or leaving the beam, or moving along it,
        is a new surface, not noise). Default 0.06 m = 3 sigma of the TiM noise (TiM5xx data
        sheet: 20 mm).
    lpf_hold_scans : int
        After this many consecutive no-echo scans a beam forgets its filtered value. Default 3.
    lpf_reset_gap_s : float
        [s] A gap between two scans longer than this restarts every beam's filter. Default 0.5.
    n_average : int
        Eq. 3.12 window [beams], odd, >= 1 (1 = no spatial filter). Default 5. The window is
        centred and shrinks at range jumps and no-echo gaps (see :func:`.filters.moving_average`).
    clip_m : float
        [m] Ranges beyond are clipped to it and never foreground (the thesis clips at 1.4 m, its
        cell). Default 5.0 m: about 4 returns on a calf at 0.333 deg (TiM5xx data sheet).

    Background
    ----------
    range_noise_m : float
        [m] 1-sigma range noise of the scanner (TiM5xx data sheet: 20 mm). Sets the margins below.
    background_margin_sigmas : float
        A beam is foreground when it lies more than ``background_margin_sigmas * range_noise_m``
        in front of its background range. Default 5 (0.10 m).
    background_dilate_beams : int
        The background of a beam is the nearest of itself and this many neighbours each side,
        so the edges of furniture do not flicker into the foreground. Default 1.
    background_min_echo_fraction : float
        A beam needs an echo in at least this fraction of the learning scans to have a static
        surface; otherwise every echo there is foreground. Default 0.1.

    Segmentation and legs
    ---------------------
    segment_gap_m : float
        [m] Largest Euclidean distance between consecutive points of one cluster (and of one
        segment for eq. 3.12). Default 0.13 m, leg_tracker's value (leg_detector: 0.06 m); 0.10 m
        cut legs in two on the twin now and then (consecutive 20 mm-noise readings differ by
        28 mm 1-sigma).
    max_hole_beams : int
        No-echo beams bridged inside a cluster (dropouts on dark clothing);
        beams with an echo behind the cluster always break it. Default 2.
    mounting_height_m : float
        [m] Height of the scan plane above the floor: chooses the leg radii of
        :func:`leg_radius_range`. Default 0.30 m (calf).
    leg_radius_m : float, optional
        [m] rho_l of eq. 3.13. Default: men P50 at the mounting height (0.062 m at the calf).
    leg_width_min_m, leg_width_max_m : float, optional
        [m] Chord width of one leg's cluster. Defaults: 1.2 x the smallest radius (60 % of the
        smallest diameter: grazing edges and partly hidden legs), and 2 x the largest radius
        x 1.15 (a leg swung by 30 deg cuts the plane in an ellipse) + 0.04 m of clothing.
    merged_width_max_m : float, optional
        [m] Widest cluster taken as two merged legs (feet together, skirts, coats: ~0.3-0.4 m). Default
        2 x ``leg_width_max_m``.
    min_points : int
        Fewest points of a leg cluster (leg_tracker: 3). Default 3.
    split_depth_m : float
        [m] A wide cluster is split between two range minima when the ridge between them lies
        this much behind the higher minimum. Default 0.03 m.
    leg_centre : {"silhouette", "circle_fit", "minimum"}
        ``"minimum"``: eq. 3.13 at the minimum of the smoothed curve (the thesis).
        ``"circle_fit"``: that estimate refined by a least-squares fit of a circle of radius
        ``leg_radius_m`` to all the cluster's points. ``"silhouette"`` (default): the bearing from
        the cluster's edges, the range from the known-radius circle on that bearing averaged over
        all points (see :mod:`.legs`). Torso RMS on the twin: 0.6-0.9 cm against 1.2-1.9 cm for
        the minimum (docs/laser-perception.md).

    People
    ------
    max_pair_m : float
        [m] Largest distance between the two legs of one person (leg_tracker 0.8 m). Default 0.8.
    gate_m : float
        [m] Largest distance from a track's predicted torso to a leg it takes. Default 0.55.
    new_track_min_dist_m : float
        [m] No new person is started closer than this to an existing one. Default 0.35.
    confirm_scans : int
        Updates a new track needs before it is reported. Default 3.
    max_coast_s : float
        [s] A track without any leg for longer is dropped (leg_detector
        ``no_observation_timeout`` 0.5 s). Default 0.6 s.
    accel_noise : float
        [m^2/s^3] White-acceleration spectral density of the constant-velocity model.
        Default 4.0 (tuned on the twin: start/stop of a 1 m/s walk within about a second).
    pair_sigma_m, single_sigma_m, merged_sigma_m, weak_sigma_m : float
        [m] Measurement noise of the torso from two legs (eq. 3.14), from one leg with the other
        hidden behind it, from a merged blob, and from one leg whose partner is missing otherwise
        (only used when the track drifted too far from that leg). Defaults 0.03, 0.06, 0.05, 0.25.
    walking_speed_mps : float
        [m/s] Speed from which a one-leg torso estimate follows the motion prediction along the
        beam instead of the legs' last separation (linear blend below; see :mod:`.people`).
        Default 0.5 m/s (half a slow walk).
    report_coasting : bool
        Report confirmed tracks that saw no leg in this scan (``legs_seen`` 0) until they are
        dropped. Default True (a person who is briefly hidden is still there).
    """

    alpha: float = 0.7
    lpf_reset_m: float = 0.06
    lpf_hold_scans: int = 3
    lpf_reset_gap_s: float = 0.5
    n_average: int = 5
    clip_m: float = 5.0
    range_noise_m: float = 0.02
    background_margin_sigmas: float = 5.0
    background_dilate_beams: int = 1
    background_min_echo_fraction: float = 0.1
    segment_gap_m: float = 0.13
    max_hole_beams: int = 2
    mounting_height_m: float = 0.30
    leg_radius_m: float | None = None
    leg_width_min_m: float | None = None
    leg_width_max_m: float | None = None
    merged_width_max_m: float | None = None
    min_points: int = 3
    split_depth_m: float = 0.03
    leg_centre: str = "silhouette"
    max_pair_m: float = 0.8
    gate_m: float = 0.55
    new_track_min_dist_m: float = 0.35
    confirm_scans: int = 3
    max_coast_s: float = 0.6
    accel_noise: float = 4.0
    pair_sigma_m: float = 0.03
    single_sigma_m: float = 0.06
    merged_sigma_m: float = 0.05
    weak_sigma_m: float = 0.25
    walking_speed_mps: float = 0.5
    report_coasting: bool = True

    def __post_init__(self) -> None:
        """Check every field (ConfigurationError naming it) and fill in the leg sizes left at None."""
        ints = (
            "lpf_hold_scans",
            "n_average",
            "background_dilate_beams",
            "max_hole_beams",
            "min_points",
            "confirm_scans",
        )
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "leg_centre":
                if v not in LEG_CENTRE_METHODS:
                    raise ConfigurationError(f"leg_centre must be one of {sorted(LEG_CENTRE_METHODS)}, got {v!r}")
            elif f.name == "report_coasting":
                if not isinstance(v, (bool, np.bool_)):
                    raise ConfigurationError(f"report_coasting must be a bool, got {type(v).__name__}")
            elif f.name in ints:
                if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
                    raise ConfigurationError(f"LaserConfig.{f.name} must be an int, got {v!r}")
            elif v is not None:
                if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                    raise ConfigurationError(f"LaserConfig.{f.name} must be a number, got {type(v).__name__}")
                if not math.isfinite(float(v)):
                    raise ConfigurationError(f"LaserConfig.{f.name} must be finite, got {v}")
        if not 0.0 < self.alpha <= 1.0:
            raise ConfigurationError(f"alpha (eq. 3.11) must lie in (0, 1], got {self.alpha}")
        if self.n_average < 1 or self.n_average % 2 == 0:
            raise ConfigurationError(f"n_average (eq. 3.12) must be an odd number of beams >= 1, got {self.n_average}")
        for name in ("lpf_hold_scans", "background_dilate_beams", "max_hole_beams"):
            if getattr(self, name) < 0:
                raise ConfigurationError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("min_points", "confirm_scans"):
            if getattr(self, name) < 1:
                raise ConfigurationError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.min_points < 2 and self.leg_centre == "circle_fit":
            raise ConfigurationError("the circle fit needs min_points >= 2")
        for name in (
            "lpf_reset_m",
            "lpf_reset_gap_s",
            "clip_m",
            "range_noise_m",
            "background_margin_sigmas",
            "segment_gap_m",
            "split_depth_m",
            "max_pair_m",
            "gate_m",
            "max_coast_s",
            "accel_noise",
            "pair_sigma_m",
            "single_sigma_m",
            "merged_sigma_m",
            "weak_sigma_m",
            "walking_speed_mps",
        ):
            if not getattr(self, name) > 0.0:
                raise ConfigurationError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.new_track_min_dist_m < 0.0:
            raise ConfigurationError(f"new_track_min_dist_m must be >= 0 m, got {self.new_track_min_dist_m}")
        if not 0.0 <= self.background_min_echo_fraction <= 1.0:
            raise ConfigurationError(
                f"background_min_echo_fraction must lie in [0, 1], got {self.background_min_echo_fraction}"
            )
        lo, hi = MOUNTING_RANGE
        if not lo <= self.mounting_height_m <= hi:
            raise ConfigurationError(
                f"mounting_height_m must lie in [{lo}, {hi}] m (ankle to above the knee), got {self.mounting_height_m}"
            )
        small, typical, large = leg_radius_range(self.mounting_height_m)
        radius = typical if self.leg_radius_m is None else float(self.leg_radius_m)
        w_min = 1.2 * small if self.leg_width_min_m is None else float(self.leg_width_min_m)
        w_max = 2.0 * large * 1.15 + 0.04 if self.leg_width_max_m is None else float(self.leg_width_max_m)
        merged = 2.0 * w_max if self.merged_width_max_m is None else float(self.merged_width_max_m)
        for name, value in (
            ("leg_radius_m", radius),
            ("leg_width_min_m", w_min),
            ("leg_width_max_m", w_max),
            ("merged_width_max_m", merged),
        ):
            object.__setattr__(self, name, value)
        if not radius > 0.0:
            raise ConfigurationError(f"leg_radius_m must be > 0 m, got {radius}")
        if not 0.0 < w_min < w_max <= merged:
            raise ConfigurationError(
                f"need 0 < leg_width_min_m < leg_width_max_m <= merged_width_max_m, got {w_min}, {w_max}, {merged} m"
            )
        if self.max_pair_m <= 2.0 * radius:
            raise ConfigurationError(
                f"max_pair_m must exceed two leg radii ({2 * radius:.3f} m), got {self.max_pair_m}"
            )

    @property
    def background_margin_m(self) -> float:
        """[m] ``background_margin_sigmas * range_noise_m`` (0.10 m by default)."""
        return self.background_margin_sigmas * self.range_noise_m

    def tracker_packed(self) -> np.ndarray:
        """The tracker kernel's parameter vector (``_track_kernels.Q_*`` layout)."""
        q = np.zeros(T.N_QPARAMS)
        q[T.Q_GATE] = self.gate_m
        q[T.Q_HALF_PAIR] = 0.5 * self.max_pair_m
        q[T.Q_RADIUS] = self.leg_radius_m
        q[T.Q_ACCEL] = self.accel_noise
        q[T.Q_SIG_PAIR] = self.pair_sigma_m
        q[T.Q_SIG_SINGLE] = self.single_sigma_m
        q[T.Q_SIG_MERGED] = self.merged_sigma_m
        q[T.Q_SIG_WEAK] = self.weak_sigma_m
        q[T.Q_WALK] = self.walking_speed_mps
        q[T.Q_NEW_MIN] = self.new_track_min_dist_m
        q[T.Q_CONFIRM] = self.confirm_scans
        q[T.Q_COAST] = self.max_coast_s
        q[T.Q_MAX_PAIR] = self.max_pair_m
        return q

    def packed(self, dtheta: float) -> np.ndarray:
        """The kernels' parameter vector (``_kernels.P_*`` layout) for beams ``dtheta`` [rad] apart."""
        p = np.zeros(K.N_PARAMS)
        p[K.P_CLIP] = self.clip_m
        p[K.P_ALPHA] = self.alpha
        p[K.P_RESET] = self.lpf_reset_m
        p[K.P_HOLD] = self.lpf_hold_scans
        p[K.P_NAVG] = self.n_average
        p[K.P_GAP] = self.segment_gap_m
        p[K.P_HOLES] = self.max_hole_beams
        p[K.P_MARGIN] = self.background_margin_m
        p[K.P_RADIUS] = self.leg_radius_m
        p[K.P_WMIN] = self.leg_width_min_m
        p[K.P_WMAX] = self.leg_width_max_m
        p[K.P_WMERGED] = self.merged_width_max_m
        p[K.P_MINPTS] = self.min_points
        p[K.P_SPLIT] = self.split_depth_m
        p[K.P_METHOD] = LEG_CENTRE_METHODS[self.leg_centre]
        p[K.P_DTHETA] = dtheta
        return p
