"""Simulated IMUs on the coworker (thesis sec. 3.2.2) and an accelerometer at the robot's EEF.

Five orientation IMUs sit on the coworker's chest, upper arms and forearms (sites ``imu_chest``,
``imu_upper_arm_left``, ...). Each reports its orientation as a unit quaternion (w, x, y, z) in
its own *reference frame*, like the gravity- and magnetometer-referenced frame of a 9-axis IMU:
z up, heading turned by ``reference_yaw`` (plus a per-sensor ``heading_offset``) from the world
(= robot base) x axis. So the robot never receives orientations in its base frame directly; the
calibration of thesis eq. (3.15)-(3.16) has to find ``w_ref^b`` first.

Frames and conventions (all quaternions w first, active, ``q_a_b`` maps b-coordinates into a):

* world: MuJoCo world, z up; the robot base frame is parallel to it (see ``safecobot.sim.mjcf``).
* segment frame: the IMU site's frame as the coworker model places it; the default mountings
  assume site z along the segment axis (pointing up on the torso, from the proximal to the distal
  joint on a limb) and, on the torso, site x pointing forward out of the chest, y to the left.
* IMU frame (thesis sec. 3.2.2): chest IMU x down along the torso, z out of the chest, y
  horizontal in the coronal plane; arm IMUs x along the limb from shoulder to elbow, or elbow to
  wrist. ``ImuSpec.mounting_wxyz`` is the IMU frame in the segment frame.
* measurement: ``q_ref_imu = Rz(-psi) q_world_seg q_seg_imu``, with ``psi`` the sensor's reference
  heading; the simulated sensor reports ``Rz(delta(t)) q_ref_imu exp(n / 2)`` with a slow heading
  drift ``delta`` (random walk plus constant rate) and white rotation noise ``n`` (sensor frame).

Not modelled: sensor fusion dynamics (lag, overshoot after fast motion), magnetic disturbance
near the robot other than the heading drift, roll/pitch drift, soft-tissue motion of the strap,
gyro/accelerometer raw channels, packet loss and wireless latency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numba import types

from .._kernel_call import CONST_VEC, FLOAT, OUT1, OUT2, PACKED, VEC, Kernel, raise_for_status
from ..errors import ConfigurationError, InputError, InputShapeError, InputTypeError, InputValueError, NonFiniteError
from ..kinematics.rotations import unit_quaternion_wxyz
from ..perception import imu_calibration as _perception_imus
from ._sensor_math import NormalBlocks, SampleClock, Scheduled, imu_orientations

#: A mounting quaternion may be written to a few digits, but no further from unit than this.
_MOUNT_NORMS = (0.5, 2.0)

#: imu_orientations through the entry point of its one signature (a dispatcher resolves 14 arguments per read).
_IMU_ORIENTATIONS = Kernel(
    imu_orientations,
    OUT2,  # site_xmat
    types.Array(types.intp, 1, "C"),  # sites
    VEC,  # q_world_base
    PACKED,  # mountings (read-only)
    CONST_VEC,  # reference yaw (read-only)
    OUT1,  # drift_yaw, advanced in place
    FLOAT,
    FLOAT,  # drift step, random-walk scale
    CONST_VEC,  # random-walk draws (a read-only NormalBlocks row)
    FLOAT,  # noise_std
    PACKED,  # unit noise (a read-only NormalBlocks draw)
    OUT2,
    OUT2,
    OUT2,  # q_meas, q_true, q_base_seg
)

#: Chest IMU in the torso frame: x_imu = -z_seg (down), y_imu = y_seg, z_imu = x_seg (out of the chest) = RotY(+90 deg).
CHEST_MOUNTING_WXYZ = tuple(_perception_imus.CHEST_MOUNTING_WXYZ.tolist())
#: Arm IMU in the limb frame: x_imu = z_seg (along the limb, proximal -> distal) = RotY(-90 deg).
LIMB_MOUNTING_WXYZ = tuple(_perception_imus.LIMB_MOUNTING_WXYZ.tolist())


@dataclass(frozen=True)
class ImuSpec:
    """One IMU: where it sits and how it is strapped on.

    Attributes
    ----------
    name : str
        Short name ("chest", "upper_arm_left", ...).
    site : str
        MuJoCo site it is attached to.
    mounting_wxyz : tuple of float
        Orientation of the IMU axes in the site (segment) frame, (w, x, y, z).
    heading_offset : float
        Extra heading of this sensor's reference frame [rad] (each 9-axis IMU settles on its own
        magnetic north); added to :attr:`ImuConfig.reference_yaw`.
    """

    name: str
    site: str
    mounting_wxyz: tuple[float, float, float, float] = LIMB_MOUNTING_WXYZ
    heading_offset: float = 0.0


#: The thesis' five IMUs: 1 chest, 2-3 left upper arm / forearm, 4-5 right upper arm / forearm.
THESIS_IMUS = (
    ImuSpec("chest", "imu_chest", CHEST_MOUNTING_WXYZ),
    ImuSpec("upper_arm_left", "imu_upper_arm_left"),
    ImuSpec("forearm_left", "imu_forearm_left"),
    ImuSpec("upper_arm_right", "imu_upper_arm_right"),
    ImuSpec("forearm_right", "imu_forearm_right"),
)


@dataclass(frozen=True)
class ImuConfig:
    """Parameters of the IMU set.

    Attributes
    ----------
    sensors : tuple of ImuSpec
    rate : float
        Output rate [Hz] (orientation stream of a wireless IMU network, ~100 Hz).
    reference_yaw : float
        Heading of the IMU reference frame x axis in the world frame [rad] (default 35 deg).
    noise_std : float
        White orientation noise, standard deviation per sensor axis [rad] (default 0.5 deg).
    yaw_random_walk : float
        Heading drift random walk [rad / sqrt(s)]: the drift's standard deviation after T seconds
        is ``yaw_random_walk * sqrt(T)`` (default 0.1 deg/sqrt(s), i.e. 2.4 deg after 10 min).
    yaw_drift_rate : float
        Constant heading drift rate [rad/s] (default 0).
    mount_misalignment_std : float
        Standard deviation per axis of a fixed random strap misalignment drawn once per sensor at
        construction [rad] (default 0: the mountings are exactly ``mounting_wxyz``).
    base_body : str
        Body whose frame the ground-truth segment orientations are given in (the robot base);
        the world frame when the model has no such body.
    """

    sensors: tuple[ImuSpec, ...] = THESIS_IMUS
    rate: float = 100.0
    reference_yaw: float = math.radians(35.0)
    noise_std: float = math.radians(0.5)
    yaw_random_walk: float = math.radians(0.1)
    yaw_drift_rate: float = 0.0
    mount_misalignment_std: float = 0.0
    base_body: str = "base"

    def __post_init__(self) -> None:
        """Raise :class:`~safecobot.errors.ConfigurationError` for a setting the IMU set cannot have."""
        if (
            not isinstance(self.sensors, tuple)
            or not self.sensors
            or not all(isinstance(s, ImuSpec) for s in self.sensors)
        ):
            raise ConfigurationError(f"sensors must be a non-empty tuple of ImuSpec, got {self.sensors!r}")
        names = [s.name for s in self.sensors]
        if len(set(names)) != len(names):
            raise ConfigurationError(f"IMU names must be unique, got {names}")
        try:
            nums = [
                float(v)
                for v in (
                    self.rate,
                    self.reference_yaw,
                    self.noise_std,
                    self.yaw_random_walk,
                    self.yaw_drift_rate,
                    self.mount_misalignment_std,
                )
            ]
            nums += [float(s.heading_offset) for s in self.sensors]
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"IMU parameters must be numbers: {exc}") from None
        if not all(math.isfinite(v) for v in nums):
            raise ConfigurationError(
                f"IMU parameters must be finite, got rate, reference_yaw, noise_std, yaw_random_walk, "
                f"yaw_drift_rate, mount_misalignment_std, heading offsets = {nums}"
            )
        if self.rate <= 0.0:
            raise ConfigurationError(f"IMU rate must be > 0 Hz, got {self.rate}")
        for label, v in (
            ("noise_std", self.noise_std),
            ("yaw_random_walk", self.yaw_random_walk),
            ("mount_misalignment_std", self.mount_misalignment_std),
        ):
            if v < 0.0:
                raise ConfigurationError(f"{label} must be >= 0, got {v}")
        for s in self.sensors:
            try:
                unit_quaternion_wxyz(s.mounting_wxyz, f"mounting_wxyz of IMU {s.name!r}", norm_range=_MOUNT_NORMS)
            except InputError as exc:  # a bad mounting is a bad setting of the IMU set
                raise ConfigurationError(str(exc)) from None


@dataclass(slots=True)
class ImuReading:
    """One sample of every IMU, with ground truth.

    Attributes
    ----------
    time : float
        Simulation time [s].
    index : int
        Sample counter of the ``rate`` schedule.
    names : tuple of str
        IMU names, row order of the arrays (k sensors).
    quat_wxyz : ndarray, shape (k, 4)
        Measured orientation of each IMU in its reference frame, (w, x, y, z), unit, w >= 0.
    true_quat_wxyz : ndarray, shape (k, 4)
        The same without noise and drift.
    segment_quat_wxyz : ndarray, shape (k, 4)
        True orientation of each segment (site) frame in the robot base frame, (w, x, y, z).
    drift_yaw : ndarray, shape (k,)
        Current heading drift of each sensor [rad].
    """

    time: float
    index: int
    names: tuple[str, ...]
    quat_wxyz: np.ndarray
    true_quat_wxyz: np.ndarray
    segment_quat_wxyz: np.ndarray
    drift_yaw: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        """Measured quaternion (4,) of the IMU called ``name``."""
        try:
            return self.quat_wxyz[self.names.index(name)]
        except ValueError:
            raise InputValueError(f"no IMU named {name!r}; IMUs are {list(self.names)}") from None


def _rotvec_quat(v: np.ndarray) -> np.ndarray:
    a = float(np.linalg.norm(v))
    if a < 1e-12:
        return np.array([1.0, *(0.5 * v)]) / math.sqrt(1.0 + 0.25 * a * a)
    return np.array([math.cos(0.5 * a), *(math.sin(0.5 * a) / a * v)])


class ImuSet(Scheduled):
    """The coworker's IMUs bound to a compiled cell.

    Parameters
    ----------
    model : mujoco.MjModel
        A cell holding the IMU sites (the coworker's MJCF part).
    config : ImuConfig
    seed : int
        Seed of noise, drift and misalignment (same seed, same readings).
    """

    def __init__(self, model, config: ImuConfig = ImuConfig(), seed: int = 0) -> None:
        import mujoco

        if not isinstance(model, mujoco.MjModel):
            raise InputTypeError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        if not isinstance(config, ImuConfig):
            raise InputTypeError(f"config must be an ImuConfig, got {type(config).__name__}")
        self.model, self.config = model, config
        self.names = tuple(s.name for s in config.sensors)
        k = len(self.names)
        ids = []
        for s in config.sensors:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s.site)
            if i < 0:
                have = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, j) for j in range(model.nsite)]
                raise ConfigurationError(f"IMU {s.name!r} needs site {s.site!r}, which the model lacks; sites: {have}")
            ids.append(i)
        self._sites = np.array(ids, dtype=np.intp)
        self._base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, config.base_body)
        self.rng = np.random.default_rng(seed)
        mount = np.array(
            [unit_quaternion_wxyz(s.mounting_wxyz, s.name, norm_range=_MOUNT_NORMS) for s in config.sensors]
        )
        if config.mount_misalignment_std > 0.0:
            from ..kinematics.rotations import quaternion_wxyz_multiply as quat_wxyz_multiply

            err = config.mount_misalignment_std * self.rng.standard_normal((k, 3))
            mount = np.array([quat_wxyz_multiply(q, _rotvec_quat(e)) for q, e in zip(mount, err)])
            mount *= np.where(mount[:, :1] < 0.0, -1.0, 1.0)
        #: Actual mountings, (k, 4) (w, x, y, z): IMU axes in the segment frame (ground truth).
        self.mounting_wxyz = np.ascontiguousarray(mount)
        self.mounting_wxyz.setflags(write=False)
        #: True reference-frame heading of each sensor in the world frame, (k,) [rad].
        self.reference_yaw = np.array([config.reference_yaw + s.heading_offset for s in config.sensors])
        self.reference_yaw.setflags(write=False)
        self.clock = SampleClock(config.rate)
        self.drift_yaw = np.zeros(k)
        self._t_last: float | None = None
        self._identity = np.array([1.0, 0.0, 0.0, 0.0])
        self._normal = NormalBlocks(self.rng, (k, 3), 64)
        self._walk = NormalBlocks(self.rng, (k,), 64)
        self._no_walk = np.zeros(k)
        self._no_walk.setflags(write=False)
        self._bound: tuple | None = None

    # ------------------------------------------------------------------ schedule (next_time, is_due: Scheduled)
    def reset(self, seed: int | None = None, t0: float = 0.0) -> None:
        """Zero the drift, restart the schedule at ``t0`` [s] and, if given, reseed noise and drift."""
        self.clock.reset(t0)
        self.drift_yaw[:] = 0.0
        self._t_last = None
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self._normal = NormalBlocks(self.rng, (len(self.names), 3), 64)
            self._walk = NormalBlocks(self.rng, (len(self.names),), 64)

    # ------------------------------------------------------------------ measurement
    def _drift_terms(self, t: float) -> tuple[float, float, np.ndarray]:
        """(constant-rate step, random-walk scale, unit draws) of the heading drift since the last read."""
        last, self._t_last = self._t_last, t
        if last is None or t == last:
            return 0.0, 0.0, self._no_walk
        dt = t - last
        if dt < 0.0:
            self._t_last = last
            raise InputValueError(
                f"IMU read at t = {t} s after a read at {last} s: time went backwards; "
                "call reset() when restarting a simulation"
            )
        c = self.config
        if c.yaw_random_walk > 0.0:
            return c.yaw_drift_rate * dt, c.yaw_random_walk * math.sqrt(dt), self._walk.next()
        return c.yaw_drift_rate * dt, 0.0, self._no_walk

    def _views(self, data) -> tuple:
        """(data, site_xmat, base orientation) views, fetched once per ``data`` (MjData attributes cost ~0.3 µs)."""
        if data.site_xmat.shape[0] != self.model.nsite:
            raise InputValueError(
                f"data has {data.site_xmat.shape[0]} sites but the IMUs' model has {self.model.nsite}: "
                "pass the MjData of the model the IMUs were built for"
            )
        q_wb = data.xquat[self._base] if self._base >= 0 else self._identity
        self._bound = (data, data.site_xmat, q_wb)
        return self._bound

    def read(self, data) -> ImuReading:
        """Sample every IMU at ``data.time`` (site poses of the last kinematics pass).

        The heading drift advances by the time since the previous read; the first read after
        construction or :meth:`reset` has zero drift.

        Raises
        ------
        NonFiniteError
            If ``data.time`` or a site pose is not finite.
        InputValueError
            If ``data`` belongs to another model, or its time is earlier than the previous read's.
        """
        t = float(data.time)
        if not math.isfinite(t):
            raise NonFiniteError(f"data.time must be finite, got {t}")
        b = self._bound
        if b is None or b[0] is not data:
            b = self._views(data)
        step, walk, unit = self._drift_terms(t)
        meas, true, seg = np.empty((3, len(self.names), 4))
        status = _IMU_ORIENTATIONS.entry(
            b[1],
            self._sites,
            b[2],
            self.mounting_wxyz,
            self.reference_yaw,
            self.drift_yaw,
            step,
            walk,
            unit,
            self.config.noise_std,
            self._normal.next(),
            meas,
            true,
            seg,
        )
        if status:
            raise_for_status(
                status,
                {"site_xmat of the IMU sites": b[1][self._sites], "base orientation": b[2]},
                detail="IMU orientations are not finite: run mj_forward on a finite state first",
            )
        index = self.clock.advance(t)
        return ImuReading(
            time=t,
            index=index,
            names=self.names,
            quat_wxyz=meas,
            true_quat_wxyz=true,
            segment_quat_wxyz=seg,
            drift_yaw=self.drift_yaw.copy(),
        )


# ---------------------------------------------------------------------- accelerometer
class AccelReading(NamedTuple):
    """One accelerometer sample (a named tuple: cheap enough for 1 kHz).

    Attributes
    ----------
    time : float
        Simulation time [s].
    acc : ndarray, shape (3,)
        Measured specific force (acceleration minus gravity) in the sensor site frame [m/s^2];
        a sensor at rest with z up reads about (0, 0, +9.81).
    true_acc : ndarray, shape (3,)
        MuJoCo's noise-free value.
    """

    time: float
    acc: np.ndarray
    true_acc: np.ndarray


@dataclass
class EefAccelerometer(Scheduled):
    """Noisy reading of the cell's ``tcp_acc`` MuJoCo accelerometer (TCP site frame).

    Parameters
    ----------
    model : mujoco.MjModel
    sensor : str
        Name of a MuJoCo ``accelerometer`` sensor (default the cell's ``tcp_acc``).
    noise_std : float
        White noise per axis [m/s^2] (default 0.05, a MEMS accelerometer at ~1 kHz bandwidth).
    bias : tuple of float
        Constant bias per axis [m/s^2].
    rate : float
        Sample rate for :meth:`is_due` [Hz].
    seed : int
    """

    model: Any  # mujoco.MjModel
    sensor: str = "tcp_acc"
    noise_std: float = 0.05
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: float = 1000.0
    seed: int = 0
    clock: SampleClock = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import mujoco

        if not isinstance(self.model, mujoco.MjModel):
            raise InputTypeError(f"model must be a mujoco.MjModel, got {type(self.model).__name__}")
        i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, self.sensor)
        if i < 0 or self.model.sensor_type[i] != mujoco.mjtSensor.mjSENS_ACCELEROMETER:
            raise ConfigurationError(f"the model has no accelerometer sensor named {self.sensor!r}")
        self._adr = int(self.model.sensor_adr[i])
        try:
            b = np.asarray(self.bias, dtype=float)
            noise = float(self.noise_std)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"accelerometer bias and noise_std must be numbers: {exc}") from None
        if b.shape != (3,):
            raise ConfigurationError(f"bias must have shape (3,) [m/s^2], got {b.shape}")
        if not (np.isfinite(b).all() and math.isfinite(noise)):
            raise ConfigurationError(f"accelerometer bias and noise_std must be finite, got {b.tolist()}, {noise}")
        if noise < 0.0:
            raise ConfigurationError(f"noise_std must be >= 0 m/s^2, got {noise}")
        self._bias = b
        self._noisy = self.noise_std > 0.0 or bool(b.any())
        self.clock = SampleClock(self.rate)
        self.rng = np.random.default_rng(self.seed)
        self._offsets = None
        self._row = 0

    def read(self, data) -> AccelReading:
        """Sample at ``data.time``: MuJoCo's value (from the last ``mj_forward``/``mj_step``) + bias + noise."""
        a = self._adr
        true = data.sensordata[a : a + 3].copy()
        x, y, z = true.tolist()
        if not math.isfinite(x + y + z):
            raise NonFiniteError(f"accelerometer {self.sensor!r} reads non-finite values {[x, y, z]}")
        if self._noisy:
            if self._offsets is None or self._row >= len(self._offsets):  # bias + noise, 1024 samples at a time
                self._offsets = self._bias + self.noise_std * self.rng.standard_normal((1024, 3))
                self._row = 0
            acc = true + self._offsets[self._row]
            self._row += 1
        else:
            acc = true.copy()
        t = data.time
        self.clock.advance(t)
        return AccelReading(t, acc, true)

    def read_log(self, times, sensor_log) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Samples due within a block of cycles logged by ``TwinRobot.step(n, sensor_log=...)``.

        ``times`` (m,) [s] are the cycles' times (after each step), ``sensor_log`` (m, nsensordata)
        their sensor data. Returns (times (k,), measured (k, 3), true (k, 3)) of the k rows at
        which the ``rate`` schedule samples, with bias and noise as :meth:`read`.
        """
        log = np.asarray(sensor_log, dtype=float)
        if log.ndim != 2 or log.shape[1] != self.model.nsensordata or log.shape[0] != np.shape(times)[0]:
            raise InputShapeError(
                f"sensor_log must have shape ({np.shape(times)[0]}, {self.model.nsensordata}), got {log.shape}"
            )
        rows = self.clock.advance_rows(times)
        true = log[rows, self._adr : self._adr + 3]
        if not np.isfinite(true).all():
            raise NonFiniteError(f"accelerometer {self.sensor!r} logged non-finite values")
        acc = true + self._bias + self.noise_std * self.rng.standard_normal(true.shape) if self._noisy else true.copy()
        return np.asarray(times, dtype=float)[rows], acc, true
