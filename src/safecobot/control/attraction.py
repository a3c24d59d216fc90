"""Attraction of the EEF towards the goal (thesis sec. 3.3.5.2, eqs. 3.29-3.32, Alg. 3.3), plain numpy.

``e = p_e - p_g`` (3.29), ``v_e.att = beta (psi_p + psi_i)`` (3.30) with the proportional term
``psi_p = -K_p e`` (3.31), the quasi-integral ``psi_i`` of Alg. 3.3 (it stops accumulating while
the human is within the influence zone, ``d_min - d_cr <= d0``) and the scale beta of eq. 3.32,
which detaches the EEF from the goal as the human comes close.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._checks import finite_array
from ..errors import ConfigurationError


def attraction_scale(d_min, d0, d_cr: float) -> np.ndarray:
    """beta in [0, 1) (eq. 3.32): ``2 / (1 + exp(-((d_min - d_cr) / d0)^2)) - 1``.

    The thesis expression is even in ``d_min - d_cr``, so it would grow again below the critical
    distance; here beta = 0 for ``d_min <= d_cr``. ``d_min = inf`` (nobody there) gives 1.
    """
    gap = np.asarray(d_min, float) - d_cr
    x = gap / np.asarray(d0, float)
    with np.errstate(over="ignore", invalid="ignore"):
        b = np.tanh(0.5 * x * x)  # = 2 / (1 + exp(-x^2)) - 1, without its cancellation at small x
    return np.where(gap > 0.0, np.where(np.isinf(gap), 1.0, b), 0.0)


def proportional_term(e, kp: float) -> np.ndarray:
    """psi_p = -K_p e [m/s] (eq. 3.31); e = p_e - p_g [m] (eq. 3.29)."""
    return -kp * np.asarray(e, float)


def integral_gate(d_min, d0, d_cr: float) -> np.ndarray:
    """True where Alg. 3.3 lets the quasi-integral accumulate: ``d_min - d_cr > d0``."""
    return np.asarray(d_min, float) - d_cr > np.asarray(d0, float)


def attraction_velocity(e, psi_i, beta, kp: float) -> np.ndarray:
    """v_e.att = beta (psi_p + psi_i) [m/s] (eq. 3.30)."""
    return np.asarray(beta, float)[..., None] * (proportional_term(e, kp) + np.asarray(psi_i, float))


@dataclass
class QuasiIntegral:
    """The quasi-integral term psi_i of Alg. 3.3 with a norm bound (anti-windup).

    Attributes
    ----------
    ki : float
        K_i [1/s^2].
    limit : float
        Bound on |psi_i| [m/s] (``math.inf`` for none).
    value : ndarray, shape (3,)
        psi_i [m/s].
    """

    ki: float
    limit: float = math.inf
    value: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ki) and self.ki >= 0.0) or not self.limit >= 0.0:
            raise ConfigurationError(f"need finite ki >= 0 and limit >= 0, got ki={self.ki}, limit={self.limit}")
        self.value = finite_array(self.value, (3,), "psi_i").copy()

    def step(self, e, dt: float, accumulate: bool) -> np.ndarray:
        """One Euler step ``psi_i <- psi_i - K_i e dt`` if ``accumulate``, else hold; then bound |psi_i|."""
        if accumulate:
            self.value = self.value - self.ki * dt * np.asarray(e, float)
            norm = float(np.linalg.norm(self.value))
            if norm > self.limit:
                self.value = self.value * (self.limit / norm)
        return self.value


__all__ = ["attraction_scale", "proportional_term", "integral_gate", "attraction_velocity", "QuasiIntegral"]
