"""Joint-limit scaling of the EEF velocity (sec. 4.1.9, eqs. 4.22-4.24, Fig. 4.4).

For each joint a factor ``alpha_i`` in [0, 1] falls smoothly, ``(1 - cos(pi d / dq)) / 2``, as the
distance ``d`` to the limit the joint is moving towards drops below ``dq``, and is 1 when the joint
moves away from it (eq. 4.22). The product (eq. 4.23) scales the command (eq. 4.24 for velocity
control; for a position-streamed robot the scaled EEF velocity is solved again, see
:class:`~safecobot.control.handguide.PreciseHandGuiding`).

Eq. 4.22 as printed tests the lower zone with the upper limit (``q_ll + dq > q > q_ul`` and
``q - q_ul``); by the symmetry of Fig. 4.4 the lower case is ``q_ll < q < q_ll + dq`` with
``d = q - q_ll``, as implemented. At or beyond a limit, moving further out, ``alpha_i = 0``.
"""

from __future__ import annotations

import numpy as np

from ..._checks import finite_array
from ...errors import InputValueError


def joint_limit_factors(q, qd, q_min, q_max, zone) -> np.ndarray:
    """``alpha_i`` (n,) of eq. 4.22 at positions q [rad] for the direction of motion qd (any units).

    Parameters
    ----------
    q, qd, q_min, q_max : array_like, shape (n,)
    zone : float or array_like, shape (n,)
        Width ``dq`` of the slow-down zone [rad], > 0.
    """
    q = finite_array(q, (None,), "q")
    n = q.shape[0]
    qd = finite_array(qd, (n,), "qd")
    lo, hi = finite_array(q_min, (n,), "q_min"), finite_array(q_max, (n,), "q_max")
    dq = np.broadcast_to(np.asarray(zone, dtype=float), (n,))
    if not (np.isfinite(dq).all() and (dq > 0.0).all()):
        raise InputValueError(f"zone must be finite and > 0 rad, got {zone}")
    return _factors(q, qd, lo, hi, dq)


def _factors(q, qd, lo, hi, dq) -> np.ndarray:
    """:func:`joint_limit_factors` on validated arrays."""
    alpha = np.ones(q.shape[0])
    down = qd < 0.0
    up = qd > 0.0
    d_lo = np.clip((q - lo) / dq, 0.0, 1.0)
    d_hi = np.clip((hi - q) / dq, 0.0, 1.0)
    alpha[down] = 0.5 * (1.0 - np.cos(np.pi * d_lo[down]))
    alpha[up] = 0.5 * (1.0 - np.cos(np.pi * d_hi[up]))
    return alpha


def joint_limit_scale(q, qd, q_min, q_max, zone) -> tuple[float, np.ndarray]:
    """``alpha_min = prod alpha_i`` (eq. 4.23) and the factors (n,)."""
    a = joint_limit_factors(q, qd, q_min, q_max, zone)
    return float(np.prod(a)), a


def scale_joint_velocity(qd_hg, q, q_min, q_max, zone) -> tuple[np.ndarray, float]:
    """``qd_cmd = alpha_min qd_hg`` (eq. 4.24) for velocity-controlled robots; returns (qd_cmd, alpha_min)."""
    qd_hg = finite_array(qd_hg, (None,), "qd_hg")
    alpha, _ = joint_limit_scale(q, qd_hg, q_min, q_max, zone)
    return alpha * qd_hg, alpha


__all__ = ["joint_limit_factors", "joint_limit_scale", "scale_joint_velocity"]
