"""The coworker's reachable occupancy: where any part of the perceived body can be within t seconds.

Each perceived capsule ``[start, end, radius]`` (robot base frame) becomes, at every sampled
instant ``t_j`` of the horizon, the same axis with the radius grown by

    r_j = r + Z_d + C + v_max * t_j                                   (ISO/TS 15066 5.5.4: S_h, C, Z_d)

- ``v_max`` the largest speed that body part is assumed to reach: by default the ISO 13855
  approach speeds, 1.6 m/s for the torso and the legs (walking) and 2.0 m/s for the arms and hands
  (reaching), configurable;
- ``Z_d`` the perception's position uncertainty and ``C`` the intrusion a body part may make before
  it is seen (the hand beyond the tracked wrist; the arms of a person the IMUs do not track).

Every point of a body part that moves no faster than ``v_max`` stays within ``v_max t`` of where it
was, so the grown capsule contains the part's reachable set at ``t`` (the Minkowski sum of the
capsule and a ball of that radius): the check is conservative for any motion within the assumed
speeds. Since the radius grows with ``t``, comparing the robot's braking trajectory with the
occupancy *at the same instants* (not with the union over the horizon) is what keeps the check from
stopping a robot that will be gone before the human arrives.

:func:`measured_occupancy` is a less conservative variant, stated as such: the capsule moves with
its measured end-point velocities and grows only by their uncertainty
``sigma_v t`` (plus ``Z_d`` and ``C``). It is only as safe as the velocity estimate; the default
shield uses :func:`reachable_occupancy`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_out, finite_array
from .._settings import number
from ..errors import InputValueError

#: ISO 13855 walking speed [m/s]: the torso and legs (and an untracked person) approach at most this fast.
WALK_SPEED = 1.6
#: ISO 13855 reaching speed of arms and hands [m/s].
REACH_SPEED = 2.0


@dataclass(frozen=True)
class OccupancyConfig:
    """Assumed speeds and margins of the reachable occupancy (SI units).

    Attributes
    ----------
    torso_speed, arm_speed : float
        ``v_max`` of the torso capsule (row 0 of a tracked coworker) and of the four arm capsules
        (rows 1-4) [m/s]; defaults ISO 13855 walking 1.6 m/s and reaching 2.0 m/s.
    other_speed : float
        ``v_max`` of the capsule of a person the laser sees but the IMUs do not track [m/s].
    position_uncertainty : float
        Z_d [m]: the laser's ±60 mm systematic + 3 x 20 mm statistical error (TiM5xx data sheet).
    intrusion : float
        C [m] for the tracked capsules: the hand beyond the IMU-tracked wrist.
    other_intrusion : float
        C [m] for an untracked person: arms reaching out of the torso capsule (shoulder to
        fingertip of a 95th-percentile man, about 0.8 m).
    """

    torso_speed: float = WALK_SPEED
    arm_speed: float = REACH_SPEED
    other_speed: float = WALK_SPEED
    position_uncertainty: float = 0.12
    intrusion: float = 0.10
    other_intrusion: float = 0.80

    def __post_init__(self) -> None:
        for name in ("torso_speed", "arm_speed", "other_speed"):
            number(f"{name} [m/s]", getattr(self, name), low=0.0, low_open=True)
        for name in ("position_uncertainty", "intrusion", "other_intrusion"):
            number(f"{name} [m]", getattr(self, name), low=0.0)


def capsule_speeds(k: int, tracked: int, config: OccupancyConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-row ``v_max`` (k,) [m/s] and margin ``Z_d + C`` (k,) [m] of a perceived table with
    ``tracked`` rows of the IMU-tracked coworker (0 or 5: torso, then the four arm capsules) first
    and one row per untracked person after them."""
    if tracked not in (0, 5) or tracked > k:
        raise InputValueError(f"tracked must be 0 or 5 rows (the coworker's upper body) and <= {k}, got {tracked}")
    speed = np.full(k, config.other_speed)
    margin = np.full(k, config.position_uncertainty + config.other_intrusion)
    if tracked:
        speed[0] = config.torso_speed
        speed[1:tracked] = config.arm_speed
        margin[:tracked] = config.position_uncertainty + config.intrusion
    return speed, margin


def _inputs(human, times) -> tuple[np.ndarray, np.ndarray]:
    h = finite_array(human, (None, 7), "human")
    t = finite_array(times, (None,), "times")
    if np.any(h[:, 6] < 0.0):
        raise InputValueError(f"human capsule radii (column 6) must be >= 0 m, got {h[:, 6].tolist()}")
    if np.any(t < 0.0):
        raise InputValueError(f"times must be >= 0 s (instants from now), got {t.tolist()}")
    return h, t


def reachable_occupancy(human, speed, margin, times, out: np.ndarray | None = None) -> np.ndarray:
    """Capsules (s, k, 7) the coworker may occupy at each instant ``times[j]`` from now [s].

    Parameters
    ----------
    human : array_like, shape (k, 7)
        Perceived capsules ``[start (3), end (3), radius]``, robot base frame [m].
    speed, margin : array_like, shape (k,)
        ``v_max`` [m/s] and ``Z_d + C`` [m] of each row (:func:`capsule_speeds`).
    times : array_like, shape (s,)
        Instants from now [s], >= 0 (the latency already passed plus the braking samples).
    out : ndarray, shape (s, k, 7), optional

    Returns
    -------
    ndarray, shape (s, k, 7)
        The axis of each capsule as perceived, radius ``r + margin + speed * t_j``.
    """
    h, t = _inputs(human, times)
    k, s = h.shape[0], t.shape[0]
    v = finite_array(speed, (k,), "speed")
    m = finite_array(margin, (k,), "margin")
    if np.any(v < 0.0) or np.any(m < 0.0):
        raise InputValueError("speed [m/s] and margin [m] must be >= 0")
    out = np.empty((s, k, 7)) if out is None else check_out(out, (s, k, 7), "out")
    out[:, :, :6] = h[None, :, :6]
    out[:, :, 6] = h[None, :, 6] + m[None, :] + v[None, :] * t[:, None]
    return out


def measured_occupancy(human, velocity, velocity_sigma, margin, times, out: np.ndarray | None = None) -> np.ndarray:
    """The less conservative variant: capsules (s, k, 7) moved by their measured end-point velocities.

    ``velocity`` (k, 2, 3) [m/s] are the start and end points' velocities (the fusion's estimate);
    each capsule's axis moves with them and its radius grows by ``margin + velocity_sigma * t``
    (``velocity_sigma`` (k,) [m/s] bounds the estimate's error). Only as safe as that bound.
    """
    h, t = _inputs(human, times)
    k, s = h.shape[0], t.shape[0]
    vel = finite_array(velocity, (k, 2, 3), "velocity")
    sig = finite_array(velocity_sigma, (k,), "velocity_sigma")
    m = finite_array(margin, (k,), "margin")
    if np.any(sig < 0.0) or np.any(m < 0.0):
        raise InputValueError("velocity_sigma [m/s] and margin [m] must be >= 0")
    out = np.empty((s, k, 7)) if out is None else check_out(out, (s, k, 7), "out")
    out[:, :, 0:3] = h[None, :, 0:3] + vel[None, :, 0, :] * t[:, None, None]
    out[:, :, 3:6] = h[None, :, 3:6] + vel[None, :, 1, :] * t[:, None, None]
    out[:, :, 6] = h[None, :, 6] + m[None, :] + sig[None, :] * t[:, None]
    return out


__all__ = [
    "REACH_SPEED",
    "WALK_SPEED",
    "OccupancyConfig",
    "capsule_speeds",
    "measured_occupancy",
    "reachable_occupancy",
]
