"""The robot's fail-safe braking trajectory and its swept capsules.

From the current state ``(q0, qd0)`` the robot brakes along its current direction of motion in
joint space (path-maintaining, stop category 2 style):

    q(t) = q0 + u(t) qd0,    qd(t) = sigma(t) qd0,    qdd(t) = sigma'(t) qd0,    sigma = du/dt

with a scalar path speed ``sigma`` falling from 1 to 0 under a jerk-limited (S-curve) profile:
path jerk ``-J`` until the path deceleration reaches ``A``, ``A`` held, then ``+J`` until
``sigma = 0`` (no constant phase when ``J`` is reached first: a triangular deceleration of peak
``sqrt(J)``). The current acceleration is not measured, so the profile starts from zero
acceleration. Every joint then satisfies

    |qd_i| <= |qd0_i|,  |qdd_i| <= A |qd0_i| <= a_max_i,  |qddd_i| <= J |qd0_i| <= j_max_i

with ``A = min_i a_max_i / |qd0_i|`` and ``J = min_i j_max_i / |qd0_i|``. Its stopping time is
``T = 1/A + A/J`` (trapezoid) or ``2/sqrt(J)`` (triangle) and, the profile being point-symmetric
about ``T/2``, it travels ``u(T) = T/2`` along the path.

Torques: at every sample ``tau = M(q) qdd + C(q, qd) qd + g(q)`` (eq. 5.1, by RNEA) must lie
within ``model.tau_max``; if not, ``A`` is lowered (a gentler stop, smaller ``M qdd``) and the
profile recomputed, a few times. Position limits: if the joint that reaches its limit first
would cross it before the robot stops, the trajectory is reported infeasible (braking harder is
not allowed, and lowering ``A`` only lengthens the stop).

:func:`swept_capsules` turns the sampled positions into robot capsules inflated by a bound of how
far any axis point can move until the next sample, so disjointness at the samples implies
disjointness over the whole trajectory (the positions between two samples lie on the joint-space
segment joining them, since ``u`` is monotone).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_out, finite_array, finite_joint_vector
from .._settings import integer, number
from ..dynamics import inverse_dynamics
from ..errors import ConfigurationError
from ..kinematics import capsule_table
from ..robots.model import RobotModel
from ._braking_kernels import braking_phases as _phases
from ._braking_kernels import braking_profile as _profile_at

#: Default time to brake from every joint's top speed at a_max [s]. Assumed, not KUKA stopping
#: data: the iiwa's stop-1 stopping times from full speed are a few tenths of a second (see the
#: robot's ISO 10218-1 Annex B stopping data for the real figures of your payload and pose).
STOP_TIME = 0.4
#: Default time for the deceleration to build up from 0 to a_max [s] (j_max = a_max / JERK_TIME).
JERK_TIME = 0.05
#: Default number of samples of the braking trajectory (both ends included).
SAMPLES = 20
# speeds below this [rad/s] count as standing still (no braking, zero-length trajectory)
_STILL = 1e-9
# relative allowance on qd_max for a start speed (a command exactly at the limit, rounded)
_SPEED_TOL = 1e-9


@dataclass(frozen=True)
class BrakingConfig:
    """Limits of the fail-safe braking (SI units).

    Attributes
    ----------
    a_max, j_max : tuple of float, optional
        Per-joint acceleration [rad/s^2] and jerk [rad/s^3] limits; by default
        ``a_max = qd_max / stop_time`` and ``j_max = a_max / jerk_time`` of the model.
    stop_time : float
        Time to stop from ``qd_max`` at ``a_max`` that derives the default ``a_max`` [s], > 0.
    jerk_time : float
        Ramp time of the deceleration that derives the default ``j_max`` [s], > 0.
    samples : int
        Samples of the trajectory, both ends included, >= 2.
    torque_retries : int
        Times ``A`` is lowered (by ``torque_backoff``) when a sample exceeds ``tau_max``.
    torque_backoff : float
        Factor in (0, 1) applied to ``A`` on each retry.
    """

    a_max: tuple[float, ...] | None = None
    j_max: tuple[float, ...] | None = None
    stop_time: float = STOP_TIME
    jerk_time: float = JERK_TIME
    samples: int = SAMPLES
    torque_retries: int = 6
    torque_backoff: float = 0.7

    def __post_init__(self) -> None:
        number("BrakingConfig.stop_time [s]", self.stop_time, low=0.0, low_open=True)
        number("BrakingConfig.jerk_time [s]", self.jerk_time, low=0.0, low_open=True)
        integer("BrakingConfig.samples", self.samples, low=2)
        integer("BrakingConfig.torque_retries", self.torque_retries, low=0)
        number("BrakingConfig.torque_backoff", self.torque_backoff, low=0.0, high=1.0, low_open=True, high_open=True)
        for name in ("a_max", "j_max"):
            values = getattr(self, name)
            if values is None:
                continue
            if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
                raise ConfigurationError(f"BrakingConfig.{name} must be a sequence of numbers, got {values!r}")
            checked = tuple(
                number(f"BrakingConfig.{name}[{i}]", v, low=0.0, low_open=True) for i, v in enumerate(values)
            )
            object.__setattr__(self, name, checked)

    def limits(self, model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """``(a_max, j_max)`` (n,) for ``model`` [rad/s^2, rad/s^3]."""
        n = model.n
        a = model.qd_max / self.stop_time if self.a_max is None else np.asarray(self.a_max, float)
        j = a / self.jerk_time if self.j_max is None else np.asarray(self.j_max, float)
        for name, arr in (("a_max", a), ("j_max", j)):
            if arr.shape != (n,):
                raise ConfigurationError(f"BrakingConfig.{name} must have {n} values (one per joint), got {arr.size}")
        return a, j


@dataclass(frozen=True)
class BrakingTrajectory:
    """A sampled fail-safe braking trajectory.

    Attributes
    ----------
    times : ndarray, shape (s,)
        Sample instants from the start of braking [s], ``0 .. stop_time``.
    q, qd : ndarray, shape (s, n)
        Joint positions [rad] and velocities [rad/s] at the samples.
    stop_time : float
        Time to standstill [s] (0 when the robot already stands still).
    deceleration, jerk : float
        Path deceleration ``A`` [1/s^2] and path jerk ``J`` [1/s^3] the profile uses.
    feasible : bool
        False when a joint starts above its ``qd_max`` (then ``stop_time`` is inf and the samples
        are the start state), when the stop would cross a joint position limit, or when it exceeds
        ``tau_max`` at a sample even at the gentlest retried deceleration; ``reason`` says which.
    reason : str
    """

    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    stop_time: float
    deceleration: float
    jerk: float
    feasible: bool
    reason: str = ""

    def path_speed(self, t: float) -> float:
        """``sigma(t)`` in [0, 1]: the fraction of the initial velocity left at ``t`` [s] (0 for a
        robot at rest or a start above ``qd_max``)."""
        return _profile_at(self.deceleration, self.jerk, float(t))[1] if self._moves() else 0.0

    def path_position(self, t: float) -> float:
        """``u(t)`` [s]: how far along ``qd0`` the robot has moved at ``t`` (``q = q0 + u qd0``)."""
        return _profile_at(self.deceleration, self.jerk, float(t))[0] if self._moves() else 0.0

    def _moves(self) -> bool:
        """The profile is defined: a finite stop from a start within the speed limits."""
        return 0.0 < self.stop_time < np.inf


def stop_time_of(A: float, J: float) -> float:
    """Stopping time [s] of the S-curve with path deceleration ``A`` and path jerk ``J``."""
    t1, t2 = _phases(A, J)
    return 2.0 * t1 + t2


def _profile(A: float, J: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(u, sigma, sigma')`` at instants ``t`` (clipped to [0, T]) of the S-curve
    (:func:`._braking_kernels.braking_profile` at each, the shield kernel's own arithmetic)."""
    rows = np.array([_profile_at(A, J, float(x)) for x in np.asarray(t, float)]).reshape(-1, 3)
    return rows[:, 0], rows[:, 1], rows[:, 2]


def braking_trajectory(model: RobotModel, q, qd, config: BrakingConfig | None = None) -> BrakingTrajectory:
    """The fail-safe braking trajectory from ``(q, qd)`` sampled at ``config.samples`` instants.

    Parameters
    ----------
    q, qd : array_like, shape (n,)
        Current joint positions [rad] and velocities [rad/s].
    config : BrakingConfig, optional

    Returns
    -------
    BrakingTrajectory
        ``qd = 0`` gives a zero-length trajectory (all samples at ``q``, ``stop_time = 0``).
    """
    cfg = BrakingConfig() if config is None else config
    n = model.n
    q0 = finite_joint_vector(q, n, "q")
    v0 = finite_joint_vector(qd, n, "qd")
    a_max, j_max = cfg.limits(model)
    s = cfg.samples
    speed = np.abs(v0)
    if speed.max() <= _STILL:
        return BrakingTrajectory(np.zeros(s), np.repeat(q0[None], s, 0), np.zeros((s, n)), 0.0, np.inf, np.inf, True)
    moving = speed > _STILL
    fast = speed > model.qd_max * (1.0 + _SPEED_TOL)
    if fast.any():  # braking never speeds up, but it cannot start below the speed it starts at
        i = int(np.flatnonzero(fast)[0])
        reason = f"joint {i + 1} starts at {speed[i]:.4g} rad/s, above its qd_max {model.qd_max[i]:.4g} rad/s"
        return BrakingTrajectory(
            np.zeros(s), np.repeat(q0[None], s, 0), np.repeat(v0[None], s, 0), np.inf, 0.0, 0.0, False, reason
        )
    A = float(np.min(a_max[moving] / speed[moving]))
    J = float(np.min(j_max[moving] / speed[moving]))
    # path room before the first joint limit in the direction of motion
    v_safe = np.where(moving, v0, 1.0)
    room = np.where(v0 > 0.0, model.q_max - q0, model.q_min - q0) / v_safe
    u_limit = float(np.min(room[moving]))
    tau = np.empty(n)
    reason = ""
    for _ in range(cfg.torque_retries + 1):
        T = stop_time_of(A, J)
        times = np.linspace(0.0, T, s)
        u, sig, acc = _profile(A, J, times)
        qs = q0[None, :] + u[:, None] * v0[None, :]
        qds = sig[:, None] * v0[None, :]
        if u_limit < 0.0 or u_limit < T / 2.0:
            reason = f"the stop would cross a joint position limit (needs {T / 2.0:.4g} s of path, has {u_limit:.4g} s)"
            return BrakingTrajectory(times, qs, qds, T, A, J, False, reason)
        worst = 0.0
        for j in range(s):
            inverse_dynamics(model, qs[j], qds[j], acc[j] * v0, out=tau)
            worst = max(worst, float(np.max(np.abs(tau) / model.tau_max)))
        if worst <= 1.0:
            return BrakingTrajectory(times, qs, qds, T, A, J, True)
        reason = f"a sample needs {worst:.3g} x tau_max"
        A *= cfg.torque_backoff
    return BrakingTrajectory(times, qs, qds, T, A / cfg.torque_backoff, J, False, reason)


def swept_reach(model: RobotModel) -> np.ndarray:
    """Bounds ``R`` (c, n) [m] of how far the axis points of capsule c can be from joint i's axis.

    ``R[c, i]`` for a capsule on link l: 0 for joints after l (they do not move it); for i = l the
    largest distance of its axis end points from the z axis of frame l (exact: the distance to a
    line is convex along the segment, and joint l does not change it); for i < l the largest
    distance of its end points from the origin of frame l plus the lengths ``sqrt(a^2 + d^2)`` of
    the links between frames i and l (the triangle inequality, valid in every configuration).
    """
    caps = model.capsule_pack
    c, n = caps.shape[0], model.n
    link_len = np.hypot(model.a, model.d)  # |origin_m - origin_{m-1}| of modified DH frame m (index m-1)
    R = np.zeros((c, n))
    for k in range(c):
        link = int(caps[k, 0])
        if link == 0:
            continue
        ends = caps[k, 1:7].reshape(2, 3)
        R[k, link - 1] = float(np.max(np.hypot(ends[:, 0], ends[:, 1])))
        r_origin = float(np.max(np.linalg.norm(ends, axis=1)))
        for i in range(link - 1, 0, -1):  # joint i (1-based) < link
            r_origin += link_len[i]  # frame i+1's origin relative to frame i
            R[k, i - 1] = r_origin
    return R


def swept_capsules(
    model: RobotModel, q_samples, out: np.ndarray | None = None, reach: np.ndarray | None = None
) -> np.ndarray:
    """Robot capsules (s, c, 7) at the samples, each covering the motion until the next sample.

    Row j is ``capsule_table(model, q_samples[j])`` with every radius grown by
    ``sum_i |q_{j+1,i} - q_{j,i}| R[c, i]`` (:func:`swept_reach`): while the joints move along
    the segment from sample j to j + 1 (as on a braking trajectory), no axis point moves farther
    than that, so the grown capsule contains the capsule at every instant in between. The last
    sample (the robot at rest) is not grown.

    Parameters
    ----------
    q_samples : array_like, shape (s, n)
        Joint positions [rad] at consecutive samples.
    out : ndarray, shape (s, c, 7), optional
    reach : ndarray, shape (c, n), optional
        :func:`swept_reach` of the model, precomputed (hot paths).
    """
    qs = finite_array(q_samples, (None, model.n), "q_samples")
    s, c = qs.shape[0], model.capsule_pack.shape[0]
    if c == 0:
        raise ConfigurationError(f"robot model {model.name!r} has no capsules to sweep")
    R = swept_reach(model) if reach is None else reach
    out = np.empty((s, c, 7)) if out is None else check_out(out, (s, c, 7), "out")
    for j in range(s):
        capsule_table(model, qs[j], out=out[j])
    if s > 1:
        dq = np.abs(np.diff(qs, axis=0))  # (s-1, n)
        out[:-1, :, 6] += dq @ R.T
    return out


__all__ = [
    "JERK_TIME",
    "SAMPLES",
    "STOP_TIME",
    "BrakingConfig",
    "BrakingTrajectory",
    "braking_trajectory",
    "stop_time_of",
    "swept_capsules",
    "swept_reach",
]
