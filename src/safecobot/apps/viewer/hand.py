"""A virtual operator's hand on the twin's handle: the force the page's jog buttons apply.

On the real robot the operator's hand pushes the handle and the F/T sensor measures it. On the
twin the page plays that hand: :class:`VirtualHand` is a :class:`~safecobot.sim.TwinRobot` hook
that applies a push at the ``tcp`` site (the handle) of the ``tool`` body through
``xfrc_applied``, so the twin's flange F/T sensor reads it exactly as it would read a real hand
and the precision hand-guiding controller reacts to it unchanged.

A push rises and falls with raised-cosine ramps (a hand does not jump), holds its force in
between, and ends by itself after its duration. Units: N, s; directions in the base frame.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError


class VirtualHand:
    """Pushes on the twin's handle; ``hooks=(hand.apply,)`` on a :class:`~safecobot.sim.TwinRobot`.

    Parameters
    ----------
    ramp : float
        Rise and fall time of a push [s] (> 0).
    """

    def __init__(self, ramp: float = 0.15) -> None:
        if not (math.isfinite(ramp) and ramp > 0):
            raise ConfigurationError(f"ramp must be a finite time > 0 s, got {ramp}")
        self.ramp = float(ramp)
        self._force = np.zeros(3)
        self._t0 = math.inf
        self._duration = 0.0
        self._body = None
        self._site = None
        #: The force [N] applied in the last physics step (base frame).
        self.force = np.zeros(3)

    def push(self, force, duration: float, t_now: float) -> None:
        """Start a push of ``force`` (3,) [N] (base frame) lasting ``duration`` [s] from ``t_now`` [s]."""
        f = np.asarray(force, dtype=float)
        if f.shape != (3,):
            raise InputShapeError(f"force must be a 3-vector [N], got shape {f.shape}")
        if not np.isfinite(f).all():
            raise NonFiniteError(f"force must be finite, got {force!r}")
        if not math.isfinite(t_now):
            raise NonFiniteError(f"t_now must be finite, got {t_now}")
        if not (math.isfinite(duration) and duration >= 2 * self.ramp):
            raise InputValueError(f"duration must be finite and >= 2 * ramp = {2 * self.ramp} s, got {duration}")
        self._force, self._t0, self._duration = f.copy(), float(t_now), float(duration)

    def release(self) -> None:
        """Take the hand off at once."""
        self._t0, self._duration = math.inf, 0.0

    def level(self, t: float) -> float:
        """Grip level in [0, 1] at time ``t`` [s] (raised-cosine ramps)."""
        s = t - self._t0
        if not (0.0 <= s <= self._duration):
            return 0.0
        r = self.ramp
        if s < r:
            return 0.5 - 0.5 * math.cos(math.pi * s / r)
        if s > self._duration - r:
            return 0.5 - 0.5 * math.cos(math.pi * (self._duration - s) / r)
        return 1.0

    def pushing(self, t: float) -> bool:
        """Whether a push is still in progress at ``t`` [s]."""
        return self._duration > 0.0 and t <= self._t0 + self._duration

    def apply(self, data, t: float) -> None:
        """TwinRobot hook: set the tool body's ``xfrc_applied`` to the push at the handle."""
        if self._body is None:
            m = data.model
            self._body = m.body("tool").id
            self._site = m.site("tcp").id
        f = self.level(t) * self._force
        r = data.site_xpos[self._site] - data.xipos[self._body]
        data.xfrc_applied[self._body, :3] = f
        data.xfrc_applied[self._body, 3:] = np.cross(r, f)
        self.force = f


__all__ = ["VirtualHand"]
