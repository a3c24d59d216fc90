"""Double-hit (double-tap) detection on the end-effector force, as KST's ``performEventFunctionAtDoubleHit``.

Pure signal processing: feed force samples, get told when the operator tapped the tool twice.
The KST client polls the force and calls the event; this module holds no socket.

Algorithm (the MATLAB client's, restated): the force component along the chosen TCP axis is
low-pass filtered (first order, time constant ``tau``), its offset is the mean of the first
``calibration`` consecutive samples that agree within ``threshold / 2`` (so a contact that is
still being released does not become the offset), and a *hit* is a rising edge of ``|f - offset|`` through ``threshold``
(re-armed once it falls below ``threshold / 2``). Two hits no further apart than ``window`` and
no closer than ``min_gap`` are a double hit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ...errors import ConfigurationError, NonFiniteError


@dataclass
class DoubleHitDetector:
    """State of a double-hit detector (see the module docstring).

    Parameters
    ----------
    threshold : float
        Force above the offset that counts as a hit [N] (KST uses about 4-5 N).
    window : float
        Longest time between the two hits [s].
    min_gap : float
        Shortest time between them [s] (one bouncy tap is not two).
    tau : float
        Low-pass time constant [s] (0: no filter).
    calibration : int
        Samples averaged into the offset before detection starts.
    baseline : float, optional
        A known offset [N] (e.g. measured before a contact): no calibration then.
    """

    threshold: float = 5.0
    window: float = 1.0
    min_gap: float = 0.08
    tau: float = 0.01
    calibration: int = 10
    baseline: float | None = None
    _filtered: float | None = field(default=None, init=False, repr=False)
    _t_last: float | None = field(default=None, init=False, repr=False)
    _window: list = field(default_factory=list, init=False, repr=False)
    _offset: float | None = field(default=None, init=False, repr=False)
    _armed: bool = field(default=True, init=False, repr=False)
    _first_hit: float | None = field(default=None, init=False, repr=False)
    hits: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not (self.threshold > 0 and self.window > self.min_gap >= 0 and self.tau >= 0 and self.calibration >= 1):
            raise ConfigurationError(
                "DoubleHitDetector needs threshold > 0 N, window > min_gap >= 0 s, tau >= 0 s and "
                f"calibration >= 1 sample; got {self.threshold}, {self.window}, {self.min_gap}, "
                f"{self.tau}, {self.calibration}"
            )
        if self.baseline is not None:
            if not math.isfinite(self.baseline):
                raise NonFiniteError(f"baseline must be finite, got {self.baseline}")
            self._offset = float(self.baseline)

    @property
    def offset(self) -> float | None:
        """The calibrated force offset [N], or None while calibrating."""
        return self._offset

    def feed(self, force: float, t: float) -> bool:
        """Add one force sample [N] at time ``t`` [s]; True when it completes a double hit."""
        force, t = float(force), float(t)
        if not (math.isfinite(force) and math.isfinite(t)):
            raise NonFiniteError(f"force sample {force} N at t = {t} s is not finite")
        if self._filtered is None or self._t_last is None or self.tau == 0.0:
            self._filtered = force
        else:
            dt = max(0.0, t - self._t_last)
            a = dt / (self.tau + dt)
            self._filtered += a * (force - self._filtered)
        self._t_last = t
        if self._offset is None:
            w = self._window
            w.append(self._filtered)
            del w[: -self.calibration]
            if len(w) == self.calibration and max(w) - min(w) < 0.5 * self.threshold:
                self._offset = sum(w) / len(w)
            return False
        dev = abs(self._filtered - self._offset)
        if self._armed and dev > self.threshold:
            self._armed = False
            self.hits += 1
            if self._first_hit is not None and self.min_gap <= t - self._first_hit <= self.window:
                self._first_hit = None
                return True
            self._first_hit = t
        elif not self._armed and dev < 0.5 * self.threshold:
            self._armed = True
        if self._first_hit is not None and t - self._first_hit > self.window:
            self._first_hit = None
        return False


__all__ = ["DoubleHitDetector"]
