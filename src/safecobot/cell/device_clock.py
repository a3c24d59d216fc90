"""A device's own time stamps on the loop's clock: the smallest observed delay fixes the offset.

A TiM stamps its scans in microseconds since power-on, an IMU network in its own seconds; the loop
runs on another clock (``Robot.time()``). With no shared clock, the offset between the two is
estimated the way a software PLL does, from arrivals: over a window of recent samples,

    offset = min_k (received_k - sent_k)        (both sides in seconds)

is the device-to-loop offset plus the *smallest* transport delay (sub-millisecond on a direct
Ethernet link or loopback), and a sample's time on the loop clock is ``device_time + offset``.
Queueing, a busy host or a stalled link then show up as latency (``received - time``) instead of
being absorbed. A window rather than all history lets the estimate follow the slow drift between a
device's crystal and the host (ppm), or a simulated device that falls behind real time. The
constant part of the transport delay cannot be seen without synchronised clocks; it is assumed
small, which holds on the cell's own network.

Device counters that wrap (the TiM's uint32 microseconds, every 71.6 min) are unwrapped first.
"""

from __future__ import annotations

import math
from collections import deque

from ..errors import ConfigurationError

#: Samples of the offset window by default (2 s of a TiM at 15 Hz, 0.3 s of IMUs at 100 Hz).
DEFAULT_WINDOW = 32


class DeviceClock:
    """Maps one device's time stamps onto the loop clock (see the module docstring).

    Parameters
    ----------
    window : int
        Arrivals the offset is the minimum over (>= 1).
    wrap : float, optional
        Period after which the device's counter wraps [s] (2**32 µs for a TiM); None: no wrap.
    """

    def __init__(self, window: int = DEFAULT_WINDOW, wrap: float | None = None) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ConfigurationError(f"window must be an int >= 1 (samples), got {window!r}")
        if wrap is not None and not (math.isfinite(wrap) and wrap > 0):
            raise ConfigurationError(f"wrap must be a finite period > 0 s or None, got {wrap!r}")
        self.window = window
        self.wrap = wrap
        self._offsets: deque[float] = deque(maxlen=window)
        self._turns = 0  # wraps seen so far
        self._last_raw: float | None = None

    def unwrap(self, raw: float) -> float:
        """The device time ``raw`` [s] with the wraps of its counter added (monotonic as the device is)."""
        raw = float(raw)
        if self.wrap is not None and self._last_raw is not None and raw < self._last_raw - 0.5 * self.wrap:
            self._turns += 1
        self._last_raw = raw
        return raw + (self._turns * self.wrap if self.wrap is not None else 0.0)

    def stamp(self, device_time: float, received: float, sent: float | None = None) -> float:
        """Record one arrival and return its time on the loop clock [s].

        Parameters
        ----------
        device_time : float
            When the sample was taken, unwrapped device time [s] (:meth:`unwrap`).
        received : float
            When it arrived, loop time [s].
        sent : float, optional
            When the device sent it, unwrapped device time [s] (a TiM's time of transmission);
            default ``device_time``. The offset is learnt from ``received - sent``, so the device's
            own processing delay (``sent - device_time``) stays part of the latency.
        """
        self._offsets.append(float(received) - float(device_time if sent is None else sent))
        return float(device_time) + min(self._offsets)

    @property
    def offset(self) -> float | None:
        """The current offset [s] (loop time = device time + offset); None before the first arrival."""
        return min(self._offsets) if self._offsets else None


__all__ = ["DEFAULT_WINDOW", "DeviceClock"]
