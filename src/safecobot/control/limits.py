"""Joint position and velocity limits and the EEF speed cap applied to a joint velocity command (plain numpy).

Applied in this order to the command ``qd`` (n,) [rad/s] at joint positions ``q``:

1. **velocity limits**: the whole vector is scaled by ``min(1, min_j qd_max_j / |qd_j|)``, which
   keeps its direction;
2. **position limits**: each joint's velocity is clipped to ``[lo_j, hi_j]`` with
   ``hi_j = qd_max_j min(1, (q_max_j - q_j) / zone)`` and ``lo_j = -qd_max_j min(1, (q_j - q_min_j) / zone)``
   (distances below zero count as zero): a joint slows down linearly over the last ``zone`` rad
   before a limit and stops at it. With ``zone >= 2 qd_max_j dt`` one cycle moves a joint at
   most half its distance to the limit, so ``q + qd dt`` never leaves ``[q_min, q_max]``; a
   joint already outside may only move back;
3. **EEF speed cap**: the vector is scaled by ``min(1, v_max / |J_e qd|)`` (J_e: positional
   Jacobian of the EEF), which keeps the direction and the two bounds above.

The controller's kernel does the same in scalar code.
"""

from __future__ import annotations

import numpy as np

#: Bits of :attr:`AvoidanceInfo.limited`.
LIMIT_VELOCITY, LIMIT_POSITION, LIMIT_EEF = 1, 2, 4


def joint_velocity_bounds(q, q_min, q_max, qd_max, zone: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint velocity interval ``[lo, hi]`` [rad/s] allowed at q by the position limits (step 2)."""
    q = np.asarray(q, float)
    up = np.maximum(np.asarray(q_max, float) - q, 0.0)
    down = np.maximum(q - np.asarray(q_min, float), 0.0)
    qd_max = np.asarray(qd_max, float)
    return -qd_max * np.minimum(1.0, down / zone), qd_max * np.minimum(1.0, up / zone)


def apply_limits(
    qd, q, q_min, q_max, qd_max, zone: float, Jv_e=None, v_max: float = np.inf
) -> tuple[np.ndarray, int, float]:
    """Limited command (n,) [rad/s], the bits of the limits that changed it and the scale factor (steps 1-3).

    Parameters
    ----------
    qd, q, q_min, q_max, qd_max : array_like, shape (n,)
        Command [rad/s], positions and limits [rad], [rad/s].
    zone : float
        Slow-down zone [rad] (``AvoidanceConfig.limit_zone``).
    Jv_e : array_like, shape (3, n), optional
        Positional EEF Jacobian; without it no EEF cap.
    v_max : float
        EEF speed cap [m/s].

    Returns
    -------
    qd : ndarray, shape (n,)
    flags : int
        ``LIMIT_VELOCITY | LIMIT_POSITION | LIMIT_EEF`` bits of the steps that changed the command.
    scale : float
        Product of the scale factors of steps 1 and 3 (1 when neither acted).
    """
    qd = np.array(qd, float)
    qd_max = np.asarray(qd_max, float)
    flags = 0
    scale = 1.0
    big = np.abs(qd) > qd_max
    if big.any():
        scale = float(np.min(qd_max[big] / np.abs(qd[big])))
        qd *= scale
        flags |= LIMIT_VELOCITY
    lo, hi = joint_velocity_bounds(q, q_min, q_max, qd_max, zone)
    clipped = np.clip(qd, lo, hi)
    if (clipped != qd).any():
        flags |= LIMIT_POSITION
    qd = clipped
    if Jv_e is not None:
        speed = float(np.linalg.norm(np.asarray(Jv_e, float) @ qd))
        if speed > v_max:
            qd *= v_max / speed
            scale *= v_max / speed
            flags |= LIMIT_EEF
    return qd, flags, scale


__all__ = [
    "LIMIT_VELOCITY",
    "LIMIT_POSITION",
    "LIMIT_EEF",
    "joint_velocity_bounds",
    "apply_limits",
]
