"""The ISO/TS 15066 protective separation distance and each of its terms, as per-cycle evidence.

ISO/TS 15066:2016 5.5.4 (now carried in ISO 10218-2:2025), in the constant-speed form over the
reaction time ``T_r`` and the stopping time ``T_s``:

    S_p = S_h + S_r + S_s + C + Z_d + Z_r
    S_h = v_h (T_r + T_s)     the human's travel while the robot reacts and stops
    S_r = v_r T_r             the robot's travel during the reaction time
    S_s = B                   the robot's travel while it stops (its braking distance)

- ``v_h``: the human's directed speed towards the robot, ``v_r`` the robot's towards the human
  [m/s]; a speed away from the other counts as 0 (it cannot shrink S_p);
- ``T_r`` [s]: detection, processing and the command path up to the stop (latency);
- ``T_s`` [s] and ``B`` [m]: the stopping time and distance, from the braking trajectory the
  shield computes, or :func:`constant_deceleration_stop` (``T_s = v_r / a``, ``B = v_r^2 / 2a``);
- ``C`` [m] intrusion distance, ``Z_d`` [m] human and ``Z_r`` [m] robot position uncertainty.

:func:`separation_terms` writes every term into a structured row (:data:`SEPARATION_DTYPE`): the
shield's per-cycle record keeps them, so a reviewer sees which term dominated. With the
constant-deceleration stop the result equals ``safecobot.cell.ssm.protective_distance`` (the
scenario yardstick), which can import :func:`protective_distance` from here.
:func:`ssm_speed_limit` inverts it: the largest robot speed towards the human whose S_p still
fits a given separation (the form of CNR's ssm_safety, with the stop at constant deceleration).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import as_float_array
from .._settings import number
from ..errors import InputTypeError, InputValueError, NonFiniteError

#: One record of the protective separation distance [m, m/s, s]: S_p, its terms and its inputs.
SEPARATION_DTYPE = np.dtype(
    [
        ("s_p", "f8"),
        ("s_h", "f8"),
        ("s_r", "f8"),
        ("s_s", "f8"),
        ("c", "f8"),
        ("z_d", "f8"),
        ("z_r", "f8"),
        ("v_h", "f8"),
        ("v_r", "f8"),
        ("t_r", "f8"),
        ("t_s", "f8"),
    ]
)


@dataclass(frozen=True)
class SeparationMargins:
    """The constant terms of S_p [m], each >= 0 (ConfigurationError otherwise).

    Attributes
    ----------
    intrusion : float
        C: how far a body part reaches into the protected space before it is seen (the hand
        beyond the IMU-tracked wrist: 0.1 m).
    human_uncertainty : float
        Z_d: the TiM5xx's ±60 mm systematic + 3 x 20 mm statistical error.
    robot_uncertainty : float
        Z_r: the robot's position measurement (joint encoders through the kinematics).
    """

    intrusion: float = 0.10
    human_uncertainty: float = 0.12
    robot_uncertainty: float = 0.01

    def __post_init__(self) -> None:
        for name in ("intrusion", "human_uncertainty", "robot_uncertainty"):
            number(f"SeparationMargins.{name} [m]", getattr(self, name), low=0.0)

    def as_dict(self) -> dict:
        return asdict(self)


def _nonneg(value, name: str, clip: bool = False) -> np.ndarray:
    a = as_float_array(value, name)
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} holds NaN or infinite values")
    if clip:
        return np.maximum(a, 0.0)
    if np.any(a < 0.0):
        raise InputValueError(f"{name} must be >= 0, got {np.min(a)}")
    return a


def constant_deceleration_stop(v_r, deceleration: float) -> tuple[np.ndarray, np.ndarray]:
    """Stopping time ``T_s = v_r / a`` [s] and distance ``B = v_r^2 / (2 a)`` [m] at deceleration a [m/s^2] > 0.

    ``v_r`` [m/s] (any shape; negatives count as 0).
    """
    a = number("deceleration [m/s^2]", deceleration, low=0.0, low_open=True)
    v = _nonneg(v_r, "v_r [m/s]", clip=True)
    return v / a, v * v / (2.0 * a)


def separation_terms(v_h, v_r, t_r, t_s, braking, margins: SeparationMargins = SeparationMargins()) -> np.ndarray:
    """S_p and each of its terms, element-wise with broadcasting.

    Parameters
    ----------
    v_h, v_r : float or array_like
        Directed speeds [m/s] of the human towards the robot and the robot towards the human
        (negatives count as 0).
    t_r, t_s : float or array_like
        Reaction and stopping time [s], >= 0.
    braking : float or array_like
        B, the robot's stopping distance [m], >= 0.
    margins : SeparationMargins
        C, Z_d, Z_r.

    Returns
    -------
    ndarray of :data:`SEPARATION_DTYPE`
        Shape of the broadcast inputs (a 0-d array for scalars: ``row["s_p"]`` is a float).
    """
    if not isinstance(margins, SeparationMargins):
        raise InputTypeError(f"margins must be a SeparationMargins, got {type(margins).__name__}")
    vh = _nonneg(v_h, "v_h [m/s]", clip=True)
    vr = _nonneg(v_r, "v_r [m/s]", clip=True)
    tr = _nonneg(t_r, "t_r [s]")
    ts = _nonneg(t_s, "t_s [s]")
    b = _nonneg(braking, "braking [m]")
    try:
        vh, vr, tr, ts, b = np.broadcast_arrays(vh, vr, tr, ts, b)
    except ValueError:
        shapes = [np.shape(x) for x in (v_h, v_r, t_r, t_s, braking)]
        raise InputValueError(f"v_h, v_r, t_r, t_s and braking must broadcast to one shape, got {shapes}") from None
    out = np.empty(vh.shape, SEPARATION_DTYPE)
    out["v_h"], out["v_r"], out["t_r"], out["t_s"] = vh, vr, tr, ts
    out["s_h"] = vh * (tr + ts)
    out["s_r"] = vr * tr
    out["s_s"] = b
    out["c"], out["z_d"], out["z_r"] = margins.intrusion, margins.human_uncertainty, margins.robot_uncertainty
    out["s_p"] = (
        out["s_h"]
        + out["s_r"]
        + out["s_s"]
        + (margins.intrusion + margins.human_uncertainty + margins.robot_uncertainty)
    )
    return out


def protective_distance(
    v_h, v_r, reaction_time: float, deceleration: float, margins: SeparationMargins = SeparationMargins()
) -> np.ndarray:
    """S_p [m] with a constant-deceleration stop (the form of ``safecobot.cell.ssm.protective_distance``).

    ``v_h``, ``v_r`` [m/s] (arrays of one shape, negatives count as 0), ``reaction_time`` T_r [s]
    >= 0 and ``deceleration`` a [m/s^2] > 0 are settings (ConfigurationError).
    """
    t_r = number("reaction_time [s]", reaction_time, low=0.0)
    t_s, b = constant_deceleration_stop(v_r, deceleration)
    return separation_terms(v_h, v_r, t_r, t_s, b, margins)["s_p"]


def ssm_speed_limit(
    distance, v_h, reaction_time: float, deceleration: float, margins: SeparationMargins = SeparationMargins()
) -> np.ndarray:
    """The largest directed robot speed v_r [m/s] whose S_p (constant-deceleration stop) fits ``distance``.

    Solves ``S_p(v_r) = v_h (T_r + v_r/a) + v_r T_r + v_r^2/(2a) + C + Z_d + Z_r = distance`` for
    v_r >= 0 (S_p grows with v_r, so every smaller speed also fits):

        v_r,max = a (sqrt(b^2 + 2 (d - v_h T_r - C - Z_d - Z_r) / a) - b),   b = T_r + v_h / a

    0 where even a robot at rest is too close (``d < S_p(0)``).

    Parameters
    ----------
    distance : float or array_like
        Separation d [m] (negative: overlapping, limit 0).
    v_h : float or array_like
        The human's directed speed towards the robot [m/s] (negatives count as 0).
    reaction_time, deceleration : float
        T_r [s] >= 0 and a [m/s^2] > 0 (settings: ConfigurationError).
    margins : SeparationMargins
        C, Z_d, Z_r.
    """
    if not isinstance(margins, SeparationMargins):
        raise InputTypeError(f"margins must be a SeparationMargins, got {type(margins).__name__}")
    t_r = number("reaction_time [s]", reaction_time, low=0.0)
    a = number("deceleration [m/s^2]", deceleration, low=0.0, low_open=True)
    d = as_float_array(distance, "distance [m]")
    if not np.isfinite(d).all():
        raise NonFiniteError("distance [m] holds NaN or infinite values")
    vh = _nonneg(v_h, "v_h [m/s]", clip=True)
    fixed = margins.intrusion + margins.human_uncertainty + margins.robot_uncertainty
    try:
        d, vh = np.broadcast_arrays(d, vh)
    except ValueError:
        shapes = (np.shape(distance), np.shape(v_h))
        raise InputValueError(f"distance and v_h must broadcast to one shape, got {shapes}") from None
    b = t_r + vh / a
    slack = d - vh * t_r - fixed
    root = np.sqrt(b * b + 2.0 * np.maximum(slack, 0.0) / a)
    return np.where(slack > 0.0, a * (root - b), 0.0)


__all__ = [
    "SEPARATION_DTYPE",
    "SeparationMargins",
    "constant_deceleration_stop",
    "protective_distance",
    "separation_terms",
    "ssm_speed_limit",
]
