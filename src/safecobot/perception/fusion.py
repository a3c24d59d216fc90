"""Fusion of laser people and IMUs into the coworker's capsules and velocities, robot base frame.

The laser pipeline (:mod:`safecobot.perception.laser`, 15 Hz) gives each person's torso position;
the five calibrated IMUs (~100 Hz) give the coworker's arm segments (eqs. 3.15-3.22). The
:class:`HumanPoseEstimator` keeps the latest of each, and :meth:`~HumanPoseEstimator.estimate`
returns at any time t (the controller's 1 kHz) a :class:`HumanPose`:

- the five upper-body capsules of the coworker wearing the IMUs (the tracked person, chosen as
  the one nearest the robot when first seen and followed by track id, then by proximity);
- velocities of every capsule end point [m/s]: the torso's from the laser tracker (constant-
  velocity Kalman filter), the arm points' as torso velocity plus the rate of change of their
  offset from the torso over successive IMU samples, low-pass filtered (time constant
  ``velocity_time_constant_s``); the torso position is extrapolated with its velocity from the
  scan time to t (at most ``laser_max_age_s`` ahead);
- :meth:`HumanPose.velocity_at` and :func:`relative_velocity`, the human-robot relative velocity
  the avoidance uses (thesis eqs. 3.23-3.28);
- other people seen by the laser, without IMUs: one upright capsule each that covers every arm
  pose (torso radius plus arm length);
- **staleness**: the age of every source; ``fresh`` is False and ``stale`` names the sources
  when the laser or an IMU is older than its limit, ``missing`` the ones never received. The
  pose is then still the last one computed, flagged; a controller must check ``fresh`` and
  react (slow down or stop) rather than use it as if it were current.

Latency (:attr:`HumanPose.latency_s`): the scan's age at t plus the temporal low-pass filter's
mean delay (``(1 - alpha) / alpha`` scan periods for eq. 3.11) for positions, plus the velocity
filter's time constant for velocities.

Pure computation: no sockets or threads; feed it from the twin, from TimClient / ImuReceiver, or
from recordings. The arithmetic of eqs. 3.16-3.22 runs in compiled kernels
(:mod:`._imu_kernels`): an IMU sample plus an estimate cost about 20 µs from Python.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import types

from .._checks import finite_array
from .._kernel_call import FLOAT, MAT, OUT1, OUT2, OUT3, PACKED, Kernel
from ..errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from . import _imu_kernels as _k
from .anthropometry import BodyDimensions
from .human_capsules import HumanCapsules, capsule_radii
from .imu_calibration import IMU_NAMES, ImuCalibration
from .imu_limbs import UPPER_BODY, pack_upper_body, upper_body_arrays

_ROWS = types.Array(types.int64, 1, "C", readonly=True)
# calibration (5, 4), readings (k, 4), reference rows, output rows (k,), q_base (5, 4)
_TO_BASE = Kernel(_k.imus_to_base, PACKED, MAT, _ROWS, _ROWS, OUT2)
# ub, floor z, q_base (5, 4), t, last (2,), tau, points (2, 4, 3), offsets, last offsets, velocity (2, 5, 3)
_OFFSETS = Kernel(_k.offset_velocity_update, OUT1, FLOAT, OUT2, FLOAT, OUT1, FLOAT, OUT3, OUT3, OUT3, OUT3)
_ALL_IMUS = np.arange(5)
_ALL_IMUS.setflags(write=False)
_F64 = np.dtype(np.float64)


@dataclass(frozen=True)
class FusionConfig:
    """Parameters of :class:`HumanPoseEstimator`.

    Attributes
    ----------
    floor_z : float
        Floor height in the robot base frame [m] (-1.0 for the thesis' robot on a 1 m table).
    laser_max_age_s : float
        A laser result older than this is stale (default 0.2 s: three scans at 15 Hz).
    imu_max_age_s : float
        An IMU sample older than this is stale (default 0.05 s: five samples at 100 Hz).
    velocity_time_constant_s : float
        Low-pass time constant of the velocity estimates [s].
    laser_filter_delay_s : float
        Mean delay of the laser pipeline's temporal filter [s], reported in ``latency_s``
        (eq. 3.11 with alpha at 15 Hz: ``(1 - alpha) / alpha / 15``).
    reacquire_distance_m : float
        When the tracked person's track ends, the nearest person within this distance of its last
        torso position becomes the coworker; otherwise the coworker counts as lost.
    """

    floor_z: float = -1.0
    laser_max_age_s: float = 0.2
    imu_max_age_s: float = 0.05
    velocity_time_constant_s: float = 0.1
    laser_filter_delay_s: float = 0.0
    reacquire_distance_m: float = 0.6

    def __post_init__(self) -> None:
        vals = (
            self.floor_z,
            self.laser_max_age_s,
            self.imu_max_age_s,
            self.velocity_time_constant_s,
            self.laser_filter_delay_s,
            self.reacquire_distance_m,
        )
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vals):
            raise ConfigurationError(f"FusionConfig values must be finite numbers, got {vals}")
        if min(vals[1:4]) <= 0.0 or vals[4] < 0.0 or vals[5] <= 0.0:
            raise ConfigurationError(
                "FusionConfig: laser_max_age_s, imu_max_age_s, velocity_time_constant_s and reacquire_distance_m"
                f" must be > 0 and laser_filter_delay_s >= 0, got {vals[1:]}"
            )


@dataclass(frozen=True)
class HumanPose:
    """The coworker at time t in the robot base frame (see the module docstring).

    Attributes
    ----------
    time : float
        [s].
    capsules : HumanCapsules or None
        The five upper-body capsules (names :data:`~safecobot.perception.imu_limbs.UPPER_BODY`),
        None while no person with IMUs has been seen.
    velocity_start, velocity_end : ndarray, shape (5, 3)
        Velocities of the capsules' start and end points [m/s] (zeros when ``capsules`` is None).
    others : tuple of HumanCapsules
        People without IMUs: one upright capsule each.
    fresh : bool
        Every source within its age limit and the coworker present.
    present : bool
        The laser saw the coworker in its latest result.
    stale : tuple of str
        Sources over their age limit: "laser" and IMU names.
    missing : tuple of str
        Sources never received.
    age_s : dict
        Age of each received source at ``time`` [s].
    latency_s : float
        Estimated delay of the positions [s] (velocities: plus the velocity time constant).
    track_id : int or None
        Laser track of the coworker.
    """

    time: float
    capsules: HumanCapsules | None
    velocity_start: np.ndarray
    velocity_end: np.ndarray
    others: tuple[HumanCapsules, ...]
    fresh: bool
    present: bool
    stale: tuple[str, ...]
    missing: tuple[str, ...]
    age_s: dict = field(default_factory=dict)
    latency_s: float = 0.0
    track_id: int | None = None

    def velocity_at(self, capsule: int, s: float) -> np.ndarray:
        """Velocity (3,) [m/s] of the point at fraction s in [0, 1] along capsule ``capsule``'s axis."""
        if not 0 <= int(capsule) < self.velocity_start.shape[0]:
            raise InputValueError(f"capsule must be 0..{self.velocity_start.shape[0] - 1}, got {capsule}")
        s = float(s)
        if not 0.0 <= s <= 1.0:
            raise InputValueError(f"s must lie in [0, 1], got {s}")
        return (1.0 - s) * self.velocity_start[capsule] + s * self.velocity_end[capsule]


def laser_filter_delay(alpha: float, scan_rate_hz: float) -> float:
    """Mean delay [s] of the temporal low-pass of eq. 3.11 with gain ``alpha`` at ``scan_rate_hz``:
    ``(1 - alpha) / alpha`` scan periods (the value for ``FusionConfig.laser_filter_delay_s``)."""
    if not (0.0 < alpha <= 1.0 and scan_rate_hz > 0.0):
        raise InputValueError(f"alpha must lie in (0, 1] and the scan rate be > 0 Hz, got {alpha}, {scan_rate_hz}")
    return (1.0 - alpha) / alpha / scan_rate_hz


def relative_velocity(pose: HumanPose, capsule: int, s: float, robot_point_velocity) -> np.ndarray:
    """Velocity (3,) [m/s] of a robot point relative to the human point at fraction s of ``capsule``:
    ``v_robot - v_human`` (the relative velocity of the avoidance, thesis eq. 3.24)."""
    return finite_array(robot_point_velocity, (3,), "robot_point_velocity") - pose.velocity_at(capsule, s)


class HumanPoseEstimator:
    """Fuses laser people and calibrated IMUs of one coworker into :class:`HumanPose`.

    Parameters
    ----------
    dims : BodyDimensions
        The coworker wearing the IMUs.
    calibration : ImuCalibration
        From :func:`~safecobot.perception.imu_calibration.calibrate_imus` (five IMUs, thesis order).
    config : FusionConfig
    """

    def __init__(
        self, dims: BodyDimensions, calibration: ImuCalibration, config: FusionConfig = FusionConfig()
    ) -> None:
        if not isinstance(dims, BodyDimensions):
            raise InputTypeError(f"dims must be a BodyDimensions, got {type(dims).__name__}")
        if not isinstance(calibration, ImuCalibration) or calibration.q_base_ref.shape != (5, 4):
            raise InputTypeError("calibration must be an ImuCalibration of the five IMUs")
        if not isinstance(config, FusionConfig):
            raise InputTypeError(f"config must be a FusionConfig, got {type(config).__name__}")
        self.dims, self.calibration, self.config = dims, calibration, config
        self._laser_time: float | None = None
        self._torso: np.ndarray | None = None  # (2,) at the scan time
        self._others: tuple[np.ndarray, ...] = ()
        self._present = False
        self._track: int | None = None
        self._imu_time = np.full(5, np.nan)
        self._q_base = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
        self._q_ref_base = np.ascontiguousarray(calibration.q_base_ref, dtype=float)
        self._ub = pack_upper_body(dims)
        self._radii = capsule_radii(dims)[:5]
        self._v_torso = np.zeros(2)
        # the arm points relative to the torso axis: their low-passed rate, the last sample and its time
        self._v_offset = np.zeros((2, 5, 3))  # start/end points relative to the torso axis
        self._offsets = np.zeros((2, 5, 3))
        self._last_offsets = np.zeros((2, 5, 3))
        self._last = np.zeros(2)  # (time [s], 1 once there is a sample)
        self._points = np.zeros((2, 4, 3))
        reach = dims.d3 + dims.d4
        self._other_radius = dims.torso_radius + reach

    # ------------------------------------------------------------------ inputs
    def update_laser(self, detections) -> None:
        """Take one laser result (:class:`~safecobot.perception.laser.LaserDetections`: ``time`` and
        ``people`` with ``torso_xy``, ``velocity_xy`` (base frame) and ``track_id``)."""
        t = float(detections.time)
        if not math.isfinite(t):
            raise NonFiniteError(f"laser time must be finite, got {t}")
        if self._laser_time is not None and t < self._laser_time:
            raise InputValueError(f"laser result at t = {t} s is older than the previous one ({self._laser_time} s)")
        people = tuple(detections.people)
        mine = self._pick(people)
        if mine is not None:
            self._torso = finite_array(mine.torso_xy, (2,), "torso_xy").copy()
            self._v_torso = finite_array(mine.velocity_xy, (2,), "velocity_xy").copy()  # the tracker's (filtered)
            self._track, self._present = mine.track_id, True
        else:
            self._present = False
        self._others = tuple(np.asarray(p.torso_xy, float).copy() for p in people if p is not mine)
        self._laser_time = t

    def _pick(self, people):
        if not people:
            return None
        if self._track is not None:
            for p in people:
                if p.track_id == self._track:
                    return p
            if self._torso is None:
                return None
            near = min(people, key=lambda p: float(np.linalg.norm(np.asarray(p.torso_xy) - self._torso)))
            gap = float(np.linalg.norm(np.asarray(near.torso_xy) - self._torso))
            return near if gap <= self.config.reacquire_distance_m else None
        return min(people, key=lambda p: float(np.linalg.norm(p.torso_xy)))  # first sight: nearest the robot

    def update_imus(self, t: float, q_ref_imu, which=None) -> None:
        """Take IMU orientations in their reference frames at time t [s]: all five (5, 4), or the
        sensors named in ``which`` (k names of :data:`IMU_NAMES`, ``q_ref_imu`` (k, 4))."""
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"IMU time must be finite, got {t}")
        if which is None:
            idx = _ALL_IMUS
        else:
            idx = np.array([self._imu_index(n) for n in which], dtype=np.int64)
        q = q_ref_imu
        plain = type(q) is np.ndarray and q.dtype is _F64 and q.ndim == 2 and q.shape[0] == idx.shape[0]
        if not plain or _TO_BASE.entry(self._q_ref_base, q, idx, idx, self._q_base):  # eq. 3.16
            # another type or layout, or a reading the kernel refused: the checked path (raises for bad input)
            self._q_base[idx] = self.calibration.to_base(q_ref_imu, idx)
        self._imu_time[idx] = t
        if self._torso is not None and not np.isnan(self._imu_time).any():
            _OFFSETS.entry(
                self._ub,
                self.config.floor_z,
                self._q_base,
                t,
                self._last,
                self.config.velocity_time_constant_s,
                self._points,
                self._offsets,
                self._last_offsets,
                self._v_offset,
            )

    @staticmethod
    def _imu_index(name: str) -> int:
        try:
            return IMU_NAMES.index(name)
        except ValueError:
            raise InputValueError(f"unknown IMU {name!r}; IMUs are {list(IMU_NAMES)}") from None

    # ------------------------------------------------------------------ output
    def estimate(self, t: float) -> HumanPose:
        """The coworker at time t [s] (see :class:`HumanPose`; check ``fresh`` before trusting it)."""
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"t must be finite, got {t}")
        c = self.config
        age, stale, missing = {}, [], []
        if self._laser_time is None:
            missing.append("laser")
        else:
            age["laser"] = t - self._laser_time
            if age["laser"] > c.laser_max_age_s:
                stale.append("laser")
        for name, t_imu in zip(IMU_NAMES, self._imu_time.tolist()):
            if t_imu != t_imu:  # NaN: never received
                missing.append(name)
            else:
                age[name] = a = t - t_imu
                if a > c.imu_max_age_s:
                    stale.append(name)
        zeros = np.zeros((5, 3))
        others = tuple(self._other_capsule(xy) for xy in self._others)
        laser_time = self._laser_time
        if self._torso is None or laser_time is None or "chest" in missing:
            return HumanPose(
                t,
                None,
                zeros,
                zeros.copy(),
                others,
                False,
                self._present,
                tuple(stale),
                tuple(missing),
                age,
                0.0,
                self._track,
            )
        dt_scan = min(max(0.0, t - laser_time), c.laser_max_age_s)  # no extrapolating far past a lost scan
        (tx, ty), (vx, vy) = self._torso.tolist(), self._v_torso.tolist()
        # extrapolate from the scan to t
        start, end = upper_body_arrays(self._ub, tx + vx * dt_scan, ty + vy * dt_scan, c.floor_z, self._q_base)
        caps = HumanCapsules(UPPER_BODY, start, end, self._radii.copy())
        vs, ve = self._v_offset + np.array([vx, vy, 0.0])
        fresh = self._present and not stale and not missing
        latency = age.get("laser", 0.0) + c.laser_filter_delay_s
        return HumanPose(
            t, caps, vs, ve, others, fresh, self._present, tuple(stale), tuple(missing), age, latency, self._track
        )

    def _other_capsule(self, xy: np.ndarray) -> HumanCapsules:
        d, fz = self.dims, self.config.floor_z
        start = np.array([[xy[0], xy[1], fz + d.trochanterion_height + d.torso_radius]])
        end = np.array([[xy[0], xy[1], fz + d.stature - d.torso_radius]])
        return HumanCapsules(("person",), start, end, np.array([self._other_radius]))


__all__ = ["FusionConfig", "HumanPose", "HumanPoseEstimator", "relative_velocity", "laser_filter_delay", "UPPER_BODY"]
