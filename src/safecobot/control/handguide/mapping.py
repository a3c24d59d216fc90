"""Coulomb/viscous mapping from the hand-guiding force and moment to EEF velocity (eqs. 4.11-4.17).

The decoupled EEF behaves like a mass under Coulomb and viscous friction with its inertia
neglected (eqs. 4.13-4.14): it moves only when the input exceeds the Coulomb threshold, at a
speed proportional to the excess:

* (4.15) ``v = f_cmd (|f_cmd| - |f_r|) / (b' |f_cmd|)`` if ``|f_cmd| > |f_r|``, else 0;
* (4.16) ``w = m_cmd (|m_cmd| - |tau_r|) / (beta' |m_cmd|)`` if ``|m_cmd| > |tau_r|``, else 0;
* (4.17) ``xdot = [v; w]``.

An optional speed cap (not in the thesis) saturates the magnitude, keeping the direction.
"""

from __future__ import annotations

import math

import numpy as np

from ..._checks import finite_array
from ...errors import InputValueError


def coulomb_viscous(cmd, threshold: float, gain: float, cap: float = math.inf) -> np.ndarray:
    """Eq. 4.15 (force -> linear velocity) or 4.16 (moment -> angular velocity).

    Parameters
    ----------
    cmd : array_like, shape (3,)
        ``f_cmd`` [N] or ``m_cmd`` [N m].
    threshold : float
        Coulomb threshold |f_r| [N] or |tau_r| [N m], >= 0.
    gain : float
        Motion constant b' [N s/m] or beta' [N m s/rad], > 0.
    cap : float
        Largest speed [m/s] or [rad/s] (inf: none).

    Returns
    -------
    ndarray, shape (3,)
        Velocity along ``cmd`` [m/s] or [rad/s]; exactly zero at or below the threshold.
    """
    c = finite_array(cmd, (3,), "cmd")
    if not (threshold >= 0.0 and gain > 0.0 and cap > 0.0):
        raise InputValueError(f"threshold must be >= 0, gain > 0 and cap > 0; got {threshold}, {gain}, {cap}")
    return _coulomb_viscous(c, threshold, gain, cap)


def _coulomb_viscous(c, threshold, gain, cap) -> np.ndarray:
    norm = math.sqrt(float(c @ c))
    if norm <= threshold or norm == 0.0:
        return np.zeros(3)
    speed = min((norm - threshold) / gain, cap)
    return c * (speed / norm)


def eef_velocity(v, w) -> np.ndarray:
    """``xdot = [v; w]`` (6,) (eq. 4.17) from the linear velocity v (3,) [m/s] and angular velocity w (3,) [rad/s]."""
    out = np.empty(6)
    out[:3] = finite_array(v, (3,), "v")
    out[3:] = finite_array(w, (3,), "w")
    return out


__all__ = ["coulomb_viscous", "eef_velocity"]
