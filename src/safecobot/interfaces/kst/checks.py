"""The checks :class:`~.client.KstClient` makes before it sends anything: plain functions of a model.

They catch programming mistakes early (a target in mm instead of m, a speed in mm/s, a joint beyond
its limit); they are not a safety function (the robot's Sunrise safety configuration is). Each
returns the checked value as float64 and raises a typed error from :mod:`safecobot.errors` whose
message names ``what`` was wrong and what is allowed.
"""

from __future__ import annotations

import math

import numpy as np

from ..._checks import finite_joint_vector
from ...errors import InputValueError
from ...robots.model import RobotModel
from .codec import _pose
from .motion import MAX_CART_SPEED

#: Slack beyond the arm's stretched length before a target counts as out of reach [m].
REACH_SLACK = 0.05


def joint_target(model: RobotModel, q, what: str) -> np.ndarray:
    """Joint positions (7,) [rad] within the position limits (a copy).

    Raises
    ------
    InputShapeError, NonFiniteError, JointLimitError
    """
    q = finite_joint_vector(q, model.n, what).copy()
    model.check_limits(q=q, what=what, consequence="nothing was sent")
    return q


def joint_velocities(model: RobotModel, qd, what: str) -> np.ndarray:
    """Joint velocities (7,) [rad/s] within the speed limits ``qd_max`` (a copy).

    Raises
    ------
    InputShapeError, NonFiniteError, JointLimitError
    """
    qd = finite_joint_vector(qd, model.n, what).copy()
    model.check_limits(qd=qd, what=what, consequence="nothing was sent")
    return qd


def reach(model: RobotModel) -> float:
    """Farthest TCP distance from the base that counts as reachable [m]: the stretched arm
    (all link lengths and offsets plus the TCP offset) plus :data:`REACH_SLACK`."""
    m = model
    return float(np.abs(m.d).sum() + np.abs(m.a).sum() + np.linalg.norm(m.tcp_offset[:3, 3])) + REACH_SLACK


def target_pose(model: RobotModel, T, what: str) -> np.ndarray:
    """A TCP pose (4, 4) [m], base frame, within :func:`reach` of the base.

    Raises
    ------
    InputTypeError, InputShapeError, NonFiniteError
        Not a numeric finite 4x4 matrix.
    InputValueError
        Not a proper homogeneous transform, or beyond the reach (a pose in mm by mistake).
    """
    T = _pose(T, what)
    r = float(np.linalg.norm(T[:3, 3]))
    if r > reach(model):
        raise InputValueError(
            f"{what}: TCP position {r:.4g} m from the base is beyond the robot's reach "
            f"({reach(model):.2f} m); this API takes metres, not millimetres"
        )
    return T


def cart_speed(speed: float, what: str) -> float:
    """A Cartesian speed in (0, :data:`~.motion.MAX_CART_SPEED`] m/s.

    Raises
    ------
    InputValueError
        Outside that range (a speed in mm/s by mistake) or not finite.
    """
    speed = float(speed)
    if not (math.isfinite(speed) and 0 < speed <= MAX_CART_SPEED):
        raise InputValueError(
            f"{what}: Cartesian speed must lie in (0, {MAX_CART_SPEED}] m/s, got {speed} (this API takes m/s, not mm/s)"
        )
    return speed


def rel_speed(rel: float, what: str) -> float:
    """A relative joint speed in (0, 1] (Sunrise's ``setJointVelocityRel``).

    Raises
    ------
    InputValueError
    """
    rel = float(rel)
    if not (math.isfinite(rel) and 0 < rel <= 1):
        raise InputValueError(f"{what}: relative joint speed must lie in (0, 1], got {rel}")
    return rel


def joint_number(k) -> int:
    """The 0-based index of joint number ``k`` = 1..7.

    Raises
    ------
    InputValueError
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= 7:
        raise InputValueError(f"joint number must be an int 1..7, got {k!r}")
    return int(k) - 1


def torque_conditions(conditions) -> list:
    """Torque conditions as a list of (joint 1..7, min, max) triples [N m]: ``conditions`` is such an
    iterable or a mapping ``{joint: (min, max)}`` (the codec checks the values)."""
    if isinstance(conditions, dict):
        return [(j, lo, hi) for j, (lo, hi) in conditions.items()]
    return list(conditions)


__all__ = [
    "joint_target",
    "joint_velocities",
    "reach",
    "target_pose",
    "cart_speed",
    "rel_speed",
    "joint_number",
    "torque_conditions",
    "REACH_SLACK",
]
