"""Repulsion-vector reshaping (thesis Alg. 3.2): the avoidance fades in (and out) after every switch.

Alg. 3.2 restarts a clock at each controller switch and scales the repulsion by
``gamma = 1 - exp(-t / tau)``, so that switching the avoidance on with the coworker close does
not throw the full repulsion at the robot in one cycle. ``tau = v_max / (5 a_max)``.

This module generalises it to switches in both directions without changing the thesis case:
after a switch at which gamma had the value gamma0, gamma relaxes exponentially towards the new
mode's target (1 with the avoidance on, 0 with it off),

    gamma(t) = target + (gamma0 - target) exp(-t / tau),

which for a switch on from the fully-off state (gamma0 = 0, target 1) is exactly Alg. 3.2, and
for a switch off fades the repulsion out over the same time constant instead of cutting it.
The controller also blends the attraction scale with it (see
:class:`~safecobot.control.AvoidanceController`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigurationError


def reshaping_gamma(t, tau: float, gamma0: float = 0.0, target: float = 1.0) -> np.ndarray:
    """gamma(t) after a switch [-]: ``target + (gamma0 - target) exp(-t / tau)``; Alg. 3.2 for the defaults.

    Parameters
    ----------
    t : float or array_like
        Time since the switch [s], >= 0.
    tau : float
        Time constant [s], > 0.
    gamma0 : float
        Value of gamma at the switch.
    target : float
        1 after switching the avoidance on, 0 after switching it off.
    """
    return target + (gamma0 - target) * np.exp(-np.asarray(t, float) / tau)


def max_step_change(dt: float, tau: float) -> float:
    """Largest change of gamma between two cycles dt apart: ``1 - exp(-dt / tau)`` (right after a switch)."""
    return -math.expm1(-dt / tau)


@dataclass
class Reshaping:
    """State of the reshaping coefficient for one controller (plain-Python twin of the kernel's).

    Call :meth:`step` once per control cycle with the mode of that cycle.

    Attributes
    ----------
    tau : float
        Time constant [s].
    active : bool
        Mode of the last cycle (avoidance on or off).
    gamma0 : float
        gamma at the last switch.
    t : float
        Time since the last switch at the start of the next cycle [s].
    gamma : float
        gamma of the last cycle.
    """

    tau: float
    active: bool = True
    gamma0: float = 0.0
    t: float = 0.0
    gamma: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tau) and self.tau > 0.0):
            raise ConfigurationError(f"tau must be finite and > 0, got {self.tau}")

    def step(self, active: bool, dt: float) -> float:
        """gamma of this cycle; a change of ``active`` since the last cycle is a switch (t0 = now)."""
        if bool(active) != self.active:
            self.active = bool(active)
            self.gamma0 = self.gamma
            self.t = 0.0
        self.gamma = float(reshaping_gamma(self.t, self.tau, self.gamma0, 1.0 if self.active else 0.0))
        self.t += dt
        return self.gamma


__all__ = ["reshaping_gamma", "max_step_change", "Reshaping"]
