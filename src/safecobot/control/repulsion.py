"""Repulsion of the robot from the human (thesis sec. 3.3.5.1, eqs. 3.23-3.28), in plain numpy.

These functions evaluate the equations on scalars or arrays (for plots, documentation and the
numpy reference step); the controller's compiled kernel evaluates the same expressions in
scalar code (``_kernels.py``), and the tests check that both agree on the regime boundaries.

Notation: ``d_min`` is the minimum signed distance between the robot's and the human's capsules
[m], ``r1`` the closest point on the robot (on a capsule axis), ``r2`` that on the human,
``s = (r1 - r2) / |r1 - r2|`` the repulsion direction and
``v_rel = (v_robot(r1) - v_human(r2)) . s`` the relative velocity [m/s], negative while the two
approach each other.
"""

from __future__ import annotations

import numpy as np


def repulsion_direction(r1, r2) -> np.ndarray:
    """Unit vector s from the human's closest point r2 to the robot's r1 (eq. 3.24).

    Returns zeros where r1 = r2 (the controller's kernel then uses the geometry kernels' normal
    rule for touching axes instead).
    """
    d = np.asarray(r1, float) - np.asarray(r2, float)
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    return np.divide(d, n, out=np.zeros_like(d), where=n > 0.0)


def relative_velocity(v_robot, v_human, s) -> np.ndarray:
    """``v_rel = (v_robot - v_human) . s`` [m/s] (eq. 3.24 context); negative = approaching."""
    return np.sum((np.asarray(v_robot, float) - np.asarray(v_human, float)) * np.asarray(s, float), axis=-1)


def influence_distance(v_rel, d1: float, c_v: float) -> np.ndarray:
    """Velocity-dependent influence distance d0 [m] (eq. 3.26).

    ``d0 = d1 - c_v v_rel`` for ``v_rel < 0`` (the zone grows with the approach speed), ``d1``
    otherwise.
    """
    v_rel = np.asarray(v_rel, float)
    return np.where(v_rel < 0.0, d1 - c_v * v_rel, d1)


def distance_repulsion(d_min, d0, d_cr: float, k1: float) -> np.ndarray:
    """Repulsion amplitude from the distance, v_rep1 [m/s] (eq. 3.25).

    ``k1 (d0 / (d_min - d_cr) - 1)`` for ``d_min - d_cr < d0``, 0 beyond. The thesis formula is
    singular at ``d_min = d_cr`` and negative below; here it is +inf for ``d_min <= d_cr`` (the
    controller caps the amplitude at ``v_rep_max``, see :func:`repulsion_amplitude`).
    """
    d_min = np.asarray(d_min, float)
    d0 = np.asarray(d0, float)
    gap = d_min - d_cr
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = k1 * (d0 / gap - 1.0)
    return np.where(gap >= d0, 0.0, np.where(gap > 0.0, inside, np.inf))


def proximity_blend(d_min, l1: float, l2: float) -> np.ndarray:
    """Proximity coefficient c in [0, 1] of the velocity repulsion (eq. 3.28).

    1 for ``d_min <= l1``, ``(1 + cos(pi (d_min - l1) / (l2 - l1))) / 2`` between, 0 from l2 on.
    """
    d_min = np.asarray(d_min, float)
    with np.errstate(invalid="ignore"):  # cos(inf) for d_min = inf, discarded below
        mid = 0.5 * (1.0 + np.cos(np.pi * (d_min - l1) / (l2 - l1)))
    return np.where(d_min <= l1, 1.0, np.where(d_min < l2, mid, 0.0))


def velocity_repulsion(v_rel, c, k2: float) -> np.ndarray:
    """Repulsion amplitude from the approach speed, v_rep2 [m/s] (eq. 3.27): ``-c k2 v_rel`` for v_rel < 0."""
    v_rel = np.asarray(v_rel, float)
    return np.where(v_rel < 0.0, -np.asarray(c, float) * k2 * v_rel, 0.0)


def repulsion_amplitude(
    d_min, v_rel, *, d1: float, c_v: float, d_cr: float, k1: float, k2: float, l1: float, l2: float, v_rep_max: float
) -> np.ndarray:
    """Base repulsion amplitude ``v_rep = min(v_rep1 + v_rep2, v_rep_max)`` [m/s] (eqs. 3.25-3.28).

    The keyword arguments are the fields of :class:`~safecobot.control.AvoidanceConfig` of the
    same names (``**{k: getattr(cfg, k) for k in ...}``).
    """
    d0 = influence_distance(v_rel, d1, c_v)
    v1 = distance_repulsion(d_min, d0, d_cr, k1)
    v2 = velocity_repulsion(v_rel, proximity_blend(d_min, l1, l2), k2)
    return np.minimum(v1 + v2, v_rep_max)


__all__ = [
    "repulsion_direction",
    "relative_velocity",
    "influence_distance",
    "distance_repulsion",
    "proximity_blend",
    "velocity_repulsion",
    "repulsion_amplitude",
]
