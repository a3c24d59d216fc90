"""The cell's view of the coworker: laser scans and IMU readings in, capsules and velocities out.

Wires the perception of :mod:`safecobot.perception` the way the thesis system runs it (sec. 3.2):
every scan goes through the laser pipeline (background subtraction, leg detection, tracking:
people on the floor, thesis Alg. 3.1); the IMU readings of the first ``calibration`` seconds,
while the coworker stands at the marked spot in the known pose, calibrate the IMUs (eq. 3.15);
after that every reading updates the fused upper body (eq. 3.16, the torso placed by the laser)
and the coworker is re-estimated. :meth:`table` gives what a controller takes: the capsules
(k, 7) and their end-point velocities (k, 2, 3), robot base frame.

The perception is *ready* when its newest estimate is fresh (the tracked coworker with current
scans and IMUs), or when nobody is tracked and nothing is stale (an empty cell); otherwise the
loop stands the robot still.
"""

from __future__ import annotations

import numpy as np

from ..errors import DeviceTimeoutError
from ..perception import BodyDimensions
from ..perception.fusion import FusionConfig, HumanPose, HumanPoseEstimator, laser_filter_delay
from ..perception.imu_calibration import calibrate_imus, calibration_pose_orientations
from ..perception.laser import LaserConfig, LaserDetections, LaserPipeline
from .sources import ImuSample, ScanSample

#: Scans of the empty cell the laser pipeline learns its background from (twin and real scanner).
BACKGROUND_SCANS = 20
_NO_HUMAN = np.zeros((0, 7))
_NO_VELOCITY = np.zeros((0, 2, 3))


class CellPerception:
    """Laser pipeline + IMU calibration + fusion for one coworker (and untracked people).

    Parameters
    ----------
    angles : ndarray, shape (m,)
        Beam angles of the scanner [rad], scanner frame.
    scanner_in_base : tuple of float
        ``(x, y, yaw)`` of the scanner in the robot base frame [m, m, rad].
    scan_rate : float
        Scan rate [Hz] (the fusion compensates the laser filter's delay with it).
    dims : BodyDimensions
        The coworker's body dimensions (the capsule model, sec. 3.2.1).
    floor_z : float
        Height of the floor in the robot base frame [m] (minus the table height).
    calibration : float
        Seconds of IMU readings, from the loop's first cycle (:meth:`begin`), that are calibration
        readings (the coworker stands at the marked spot in the calibration pose).
    calibration_heading : float
        The coworker's heading in the calibration pose [rad], base frame.
    laser : LaserConfig
        Laser pipeline settings.
    scan_max_age, imu_max_age : float
        Ages [s] beyond which the fusion calls a scan or an IMU reading stale (the sources'
        ``stale_after``).
    """

    def __init__(
        self,
        angles: np.ndarray,
        scanner_in_base: tuple[float, float, float],
        scan_rate: float,
        dims: BodyDimensions,
        floor_z: float,
        calibration: float,
        calibration_heading: float,
        laser: LaserConfig | None = None,
        *,
        scan_max_age: float = 0.2,
        imu_max_age: float = 0.05,
    ) -> None:
        self.laser_config = laser or LaserConfig()
        self.laser = LaserPipeline(angles, self.laser_config, scanner_in_base=scanner_in_base)
        self.dims = dims
        self.calibration = float(calibration)
        #: Loop time [s] until which IMU readings calibrate (set by :meth:`begin`).
        self.calibration_end = self.calibration
        self._begun = False
        self.calibration_heading = float(calibration_heading)
        self.fusion_config = FusionConfig(
            floor_z=floor_z,
            laser_max_age_s=scan_max_age,
            imu_max_age_s=imu_max_age,
            laser_filter_delay_s=laser_filter_delay(self.laser_config.alpha, scan_rate),
        )
        self.estimator: HumanPoseEstimator | None = None
        self.pose: HumanPose | None = None
        self._calibration: list[np.ndarray] = []
        self._pending: LaserDetections | None = None  # detections of scans before the estimator exists
        self._table, self._velocity = _NO_HUMAN, _NO_VELOCITY

    def begin(self, t0: float) -> None:
        """The loop starts at loop time ``t0`` [s]: calibration readings are those before ``t0 + calibration``
        (a real robot's clock has run since its connection, the twin's starts at 0). Only the first call
        counts: a loop that runs again goes on with the calibration it has."""
        if not self._begun:
            self.calibration_end = float(t0) + self.calibration
            self._begun = True

    def learn_background(self, scans: np.ndarray) -> None:
        """Learn the empty cell from scans (s, m) [m] (before the coworker enters)."""
        self.laser.learn_background(scans)

    def on_scan(self, sample: ScanSample) -> None:
        """Process one scan (its ``time`` on the loop clock)."""
        det = self.laser.process(sample.ranges, sample.time)
        if self.estimator is not None:
            self.estimator.update_laser(det)
        else:
            self._pending = det

    def on_imus(self, sample: ImuSample) -> None:
        """Take one IMU reading: a calibration reading before ``calibration_end``, else a fusion update
        followed by a new estimate at the reading's time."""
        t = sample.time
        if t < self.calibration_end:
            self._calibration.append(sample.quat_wxyz)
            return
        if self.estimator is None:
            self._start_fusion()
        assert self.estimator is not None
        self.estimator.update_imus(t, sample.quat_wxyz)
        self.pose = self.estimator.estimate(t)
        self._table, self._velocity = _human_table(self.pose)

    def _start_fusion(self) -> None:
        if not self._calibration:
            raise DeviceTimeoutError(
                f"no IMU reading arrived during the calibration phase (until {self.calibration_end:g} s): "
                "check that the IMU stream reaches this machine"
            )
        cal = calibrate_imus(
            np.mean(self._calibration, axis=0), calibration_pose_orientations(self.dims, self.calibration_heading)
        )
        self.estimator = HumanPoseEstimator(self.dims, cal, self.fusion_config)
        if self._pending is not None:
            self.estimator.update_laser(self._pending)

    @property
    def ready(self) -> bool:
        """The newest estimate may be acted on (see the module docstring)."""
        p = self.pose
        return p is not None and (p.fresh or (not p.present and not p.stale))

    @property
    def tracked(self) -> int:
        """Rows of the IMU-tracked coworker at the head of :meth:`table` (5: torso and arms; 0: none)."""
        p = self.pose
        return 5 if p is not None and p.capsules is not None and p.present else 0

    @property
    def latency(self) -> float:
        """Age of the perceived coworker [s]: the newest scan's age plus the laser filter's delay (0 before
        any estimate)."""
        return 0.0 if self.pose is None else float(self.pose.latency_s)

    @property
    def held(self) -> bool:
        """An estimate exists but is not fresh: the robot stands still because of it."""
        return self.pose is not None and not self.ready

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Perceived capsules (k, 7) ``[start, end, radius]`` and their end-point velocities (k, 2, 3),
        robot base frame [m, m/s]: the tracked coworker's upper body and a capsule per other person."""
        return self._table, self._velocity


def _human_table(pose: HumanPose) -> tuple[np.ndarray, np.ndarray]:
    rows, vel = [], []
    if pose.capsules is not None and pose.present:
        c = pose.capsules
        rows.append(np.column_stack([c.start, c.end, c.radius]))
        vel.append(np.stack([pose.velocity_start, pose.velocity_end], axis=1))
    for o in pose.others:
        rows.append(np.column_stack([o.start, o.end, o.radius]))
        vel.append(np.zeros((1, 2, 3)))
    if not rows:
        return _NO_HUMAN, _NO_VELOCITY
    return np.ascontiguousarray(np.vstack(rows)), np.ascontiguousarray(np.concatenate(vel))


__all__ = ["BACKGROUND_SCANS", "CellPerception"]
