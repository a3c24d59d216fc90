"""Pure helper math of the simulated sensors: quaternion kernels and a periodic sample clock.

Quaternions are (w, x, y, z), Hamilton convention, active rotations: ``q_a_b`` rotates
vectors given in frame b into frame a, and ``q_a_c = q_a_b * q_b_c``. Every output quaternion
is unit length with ``w >= 0`` (one hemisphere, so that logs and averages are unambiguous).

The Numba kernels work on plain float64 arrays, one row per sensor, and write into
preallocated outputs; plain-numpy references of them live in ``tests/sim/test_imus.py``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._kernel_call import NONFINITE, OK
from ..errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError


@njit(cache=True, inline="always")
def _qmul(aw, ax, ay, az, bw, bx, by, bz):
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@njit(cache=True, inline="always")
def _mat2quat(R, k):
    """Quaternion (w, x, y, z) of the row-major 3x3 matrix R[k, 0:9] (Shepperd's method)."""
    r00, r01, r02 = R[k, 0], R[k, 1], R[k, 2]
    r10, r11, r12 = R[k, 3], R[k, 4], R[k, 5]
    r20, r21, r22 = R[k, 6], R[k, 7], R[k, 8]
    t = r00 + r11 + r22
    if t >= r00 and t >= r11 and t >= r22:
        w = 0.5 * math.sqrt(max(1.0 + t, 0.0))
        f = 0.25 / w
        return w, (r21 - r12) * f, (r02 - r20) * f, (r10 - r01) * f
    if r00 >= r11 and r00 >= r22:
        x = 0.5 * math.sqrt(max(1.0 + 2.0 * r00 - t, 0.0))
        f = 0.25 / x
        return (r21 - r12) * f, x, (r01 + r10) * f, (r02 + r20) * f
    if r11 >= r22:
        y = 0.5 * math.sqrt(max(1.0 + 2.0 * r11 - t, 0.0))
        f = 0.25 / y
        return (r02 - r20) * f, (r01 + r10) * f, y, (r12 + r21) * f
    z = 0.5 * math.sqrt(max(1.0 + 2.0 * r22 - t, 0.0))
    f = 0.25 / z
    return (r10 - r01) * f, (r02 + r20) * f, (r12 + r21) * f, z


@njit(cache=True, inline="always")
def _store(out, k, w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        n = -n
    out[k, 0] = w / n
    out[k, 1] = x / n
    out[k, 2] = y / n
    out[k, 3] = z / n


@njit(cache=True)
def imu_orientations(
    site_xmat,
    sites,
    q_world_base,
    q_site_imu,
    ref_yaw,
    drift_yaw,
    drift_step,
    walk_scale,
    walk_unit,
    noise_std,
    unit_noise,
    q_meas,
    q_true,
    q_base_seg,
):
    """Orientation of k IMUs in their reference frames, noisy and noise-free.

    For sensor k, with ``R_world_seg`` its site orientation:

    * true segment orientation in the robot base frame ``q_base_seg = q_world_base^-1 q_world_seg``;
    * true IMU orientation in its reference frame
      ``q_ref_imu = Rz(-ref_yaw_k) q_world_seg q_site_imu_k`` (the reference frame is the world
      frame turned by ``ref_yaw_k`` about the vertical);
    * measured ``Rz(drift_yaw_k) q_ref_imu exp(noise_rotvec_k / 2)``: a heading error of the
      reference and a small white rotation in the sensor frame.

    Parameters
    ----------
    site_xmat : ndarray, shape (nsite, 9)
        Row-major site orientations in the world frame (MuJoCo's ``data.site_xmat``).
    sites : ndarray of int64, shape (k,)
        Row of each IMU's site in ``site_xmat``.
    q_world_base : ndarray, shape (4,)
        Robot base orientation in the world frame (w, x, y, z).
    q_site_imu : ndarray, shape (k, 4)
        Mounting: IMU axes in the segment (site) frame (w, x, y, z).
    ref_yaw : ndarray, shape (k,)
        Reference-frame heading [rad].
    drift_yaw : ndarray, shape (k,)
        Heading drift [rad], first advanced in place by ``drift_step + walk_scale * walk_unit``
        (constant rate times dt, and a random-walk step of standard deviation ``walk_scale``).
    drift_step, walk_scale : float
        [rad].
    walk_unit : ndarray, shape (k,)
        Standard normal draws of the random walk.
    noise_std : float
        Standard deviation of the white orientation noise per axis [rad].
    unit_noise : ndarray, shape (k, 3)
        Standard normal draws: the noise rotation vectors are ``noise_std * unit_noise``, sensor frame.
    q_meas, q_true, q_base_seg : ndarray, shape (k, 4)
        Outputs (w, x, y, z), unit, ``w >= 0``.

    Returns
    -------
    int
        ``OK``, or ``NONFINITE`` when an input was not finite (outputs are then not to be used);
        see :class:`safecobot._kernel_call.Status`.
    """
    bw, bx, by, bz = q_world_base[0], -q_world_base[1], -q_world_base[2], -q_world_base[3]
    status = OK
    for k in range(sites.shape[0]):
        drift_yaw[k] += drift_step + walk_scale * walk_unit[k]
        sw, sx, sy, sz = _mat2quat(site_xmat, sites[k])
        gw, gx, gy, gz = _qmul(bw, bx, by, bz, sw, sx, sy, sz)
        _store(q_base_seg, k, gw, gx, gy, gz)
        # Rz(-yaw) * q_world_seg * q_site_imu
        h = -0.5 * ref_yaw[k]
        tw, tx, ty, tz = _qmul(math.cos(h), 0.0, 0.0, math.sin(h), sw, sx, sy, sz)
        tw, tx, ty, tz = _qmul(tw, tx, ty, tz, q_site_imu[k, 0], q_site_imu[k, 1], q_site_imu[k, 2], q_site_imu[k, 3])
        _store(q_true, k, tw, tx, ty, tz)
        # Rz(drift) * q_true * exp(noise)
        h = 0.5 * drift_yaw[k]
        mw, mx, my, mz = _qmul(math.cos(h), 0.0, 0.0, math.sin(h), tw, tx, ty, tz)
        vx, vy, vz = noise_std * unit_noise[k, 0], noise_std * unit_noise[k, 1], noise_std * unit_noise[k, 2]
        a = math.sqrt(vx * vx + vy * vy + vz * vz)
        if a > 1e-12:
            s = math.sin(0.5 * a) / a
            nw, nx, ny, nz = math.cos(0.5 * a), vx * s, vy * s, vz * s
        else:
            nw, nx, ny, nz = 1.0, 0.5 * vx, 0.5 * vy, 0.5 * vz
        mw, mx, my, mz = _qmul(mw, mx, my, mz, nw, nx, ny, nz)
        _store(q_meas, k, mw, mx, my, mz)
        for j in range(4):
            if not (math.isfinite(q_meas[k, j]) and math.isfinite(q_true[k, j]) and math.isfinite(q_base_seg[k, j])):
                status = NONFINITE
    return status


def quat_wxyz_about_z(angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about z."""
    return np.array([math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle)])


@njit(cache=True)
def measured_ranges(true_r, gid, unit_noise, sigma, bias, range_min, range_max, dropped, out):
    """Scanner ranges out (n,) [m]: ``clip(true + bias + sigma * noise, range_min, range_max)``, 0 = no echo.

    No echo where the beam met nothing (``gid < 0``), closer than ``range_min``, or ``dropped``
    (a bool mask (n,) of dropouts, or an empty array for none). The clip keeps a noisy echo
    within the working range (at least 0.1 mm, so that it never reads as "no echo").
    """
    lo = max(range_min, 1e-4)
    for i in range(true_r.shape[0]):
        r = true_r[i]
        if gid[i] < 0 or r < range_min or (dropped.shape[0] > 0 and dropped[i]):
            out[i] = 0.0
        else:
            out[i] = min(max(r + bias + sigma * unit_noise[i], lo), range_max)


class NormalBlocks:
    """Standard-normal draws of a fixed shape, generated in blocks (one generator call per ``block`` draws).

    Drawing a few numbers from a NumPy generator costs ~2 µs per call; sensors sampled at 1 kHz
    take them from a block instead. The sequence depends only on the seed, shape and block size.

    Parameters
    ----------
    rng : numpy.random.Generator
    shape : tuple of int
        Shape of one draw.
    block : int
        Draws per generator call.
    """

    def __init__(self, rng: np.random.Generator, shape: tuple[int, ...], block: int = 256) -> None:
        self.rng, self.shape, self.block = rng, tuple(shape), int(block)
        self._buf = np.empty((0, *self.shape))
        self._i = 0

    def next(self) -> np.ndarray:
        """One draw of shape ``shape`` (a read-only view; copy it to keep it)."""
        if self._i >= len(self._buf):
            self._buf = self.rng.standard_normal((self.block, *self.shape))
            self._buf.setflags(write=False)
            self._i = 0
        self._i += 1
        return self._buf[self._i - 1]


class SampleClock:
    """Periodic sample times ``t0 + k / rate`` and which of them is due.

    A simulated sensor samples at the first simulation time at or after each nominal sample time
    (so with a 1 kHz physics step a 15 Hz scanner's samples carry up to 1 ms of jitter).

    Parameters
    ----------
    rate : float
        Samples per second [Hz], > 0.
    t0 : float
        Time of sample 0 [s].
    """

    #: Tolerance on time comparisons [s]: float sums of physics steps are not exact.
    EPS = 1e-9

    def __init__(self, rate: float, t0: float = 0.0) -> None:
        rate, t0 = float(rate), float(t0)
        if not (math.isfinite(rate) and rate > 0.0):
            raise ConfigurationError(f"sample rate must be a finite number > 0 Hz, got {rate}")
        if not math.isfinite(t0):
            raise NonFiniteError(f"t0 must be finite, got {t0}")
        self.rate, self.period, self.t0 = rate, 1.0 / rate, t0
        #: Nominal sample k of the next due time ``t0 + k / rate``.
        self.next_index = 0
        #: Samples taken so far (the sensor's sample counter).
        self.count = 0

    @property
    def next_time(self) -> float:
        """Nominal time of the next sample [s]."""
        return self.t0 + self.next_index * self.period

    def is_due(self, t: float) -> bool:
        """True when a sample is due at simulation time ``t`` [s] (``t >= next_time``)."""
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"time must be finite, got {t}")
        return t + self.EPS >= self.next_time

    def advance(self, t: float) -> int:
        """Mark a sample taken at time ``t`` [s]; returns its counter value (0, 1, 2, ...).

        The next sample is due at the first nominal time after ``t``; nominal times that passed
        without a sample are skipped, and an early sample does not move the schedule back.
        """
        passed = math.floor((float(t) - self.t0) / self.period + self.EPS)
        self.next_index = max(self.next_index, passed + 1)
        self.count += 1
        return self.count - 1

    def advance_rows(self, times) -> np.ndarray:
        """:meth:`advance` over a block of non-decreasing sample instants ``times`` (m,) [s].

        Returns the indices of the rows at which a sample was due (and is now taken): the
        first row at or after each nominal time, exactly as calling ``is_due``/``advance`` row by row.
        """
        t = np.asarray(times, dtype=float)
        if t.ndim != 1:
            raise InputShapeError(f"times must be a 1-D array (m,) [s], got shape {t.shape}")
        if not np.isfinite(t).all():
            raise NonFiniteError("times must be finite")
        if t.size and np.any(np.diff(t) < 0.0):
            raise InputValueError("times must not decrease")
        passed = np.floor((t - self.t0) / self.period + self.EPS).astype(np.int64)
        prev = np.concatenate(([self.next_index - 1], passed[:-1]))
        rows = np.flatnonzero((passed >= self.next_index) & (passed > prev))
        if rows.size:
            self.next_index = max(self.next_index, int(passed[rows[-1]]) + 1)
            self.count += int(rows.size)
        return rows

    def reset(self, t0: float = 0.0) -> None:
        """Restart the schedule with sample 0 at ``t0`` [s]."""
        t0 = float(t0)
        if not math.isfinite(t0):
            raise NonFiniteError(f"t0 must be finite, got {t0}")
        self.t0 = t0
        self.next_index = 0
        self.count = 0


class Scheduled:
    """Mixin for sensors that own a :class:`SampleClock` as ``self.clock``."""

    clock: SampleClock

    @property
    def next_time(self) -> float:
        """Nominal time of the next sample [s] (``t0 + k / rate``)."""
        return self.clock.next_time

    def is_due(self, t: float) -> bool:
        """True when a sample is due at simulation time ``t`` [s]."""
        return self.clock.is_due(t)

    def cycles_until_due(self, t: float, dt: float) -> int:
        """Control cycles of ``dt`` [s] from time ``t`` to the first cycle at or after the next sample
        time (at least 1): how far ``TwinRobot.step(n)`` may run before this sensor must be read."""
        return max(1, math.ceil((self.clock.next_time - float(t) - SampleClock.EPS) / dt - 1e-6))
