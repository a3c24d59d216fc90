"""What a real sensor stream did: counts of what arrived, what was lost or too old, and its latency.

Both device sources (:class:`~.tim_source.TimScanSource`, :class:`~.imu_source.ImuStreamSource`)
report a :class:`SourceStats` snapshot; the loop puts the figures beside its own metrics.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass

import numpy as np

#: Latencies kept for the percentiles (the newest; ~4.5 min of a TiM, ~40 s of the IMU set).
LATENCY_WINDOW = 4096


@dataclass(frozen=True)
class SourceStats:
    """A snapshot of one source's stream.

    Attributes
    ----------
    received : int
        Samples that arrived (a scan telegram; an IMU sample of one sensor).
    delivered : int
        Samples the loop took (:meth:`poll` returned them).
    superseded : int
        Samples that arrived but were replaced by a newer one before the loop polled.
    lost : int
        Samples the device numbered that never arrived (gaps in its counters).
    late : int
        Samples that were older than the source's ``stale_after`` when they arrived.
    rejected : int
        Samples refused: a malformed telegram or datagram, a beam layout that changed.
    reconnects : int
        Times the connection was opened again after it broke or fell silent.
    latency_ms_p50, latency_ms_p99 : float or None
        Latency ``received - time`` of the samples that arrived [ms]; None before any did.
    last_error : str
        The newest problem of the stream ("" if none).
    """

    received: int
    delivered: int
    superseded: int
    lost: int
    late: int
    rejected: int
    reconnects: int
    latency_ms_p50: float | None
    latency_ms_p99: float | None
    last_error: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


class LatencyLog:
    """The newest :data:`LATENCY_WINDOW` latencies [s] and their percentiles [ms]."""

    def __init__(self, window: int = LATENCY_WINDOW) -> None:
        self._values: deque[float] = deque(maxlen=window)

    def add(self, latency: float) -> None:
        if math.isfinite(latency):
            self._values.append(float(latency))

    def percentile_ms(self, q: float) -> float | None:
        """The ``q``-th percentile [ms] (0..100), None while empty."""
        if not self._values:
            return None
        return float(np.percentile(np.fromiter(self._values, float), q)) * 1e3


__all__ = ["LATENCY_WINDOW", "LatencyLog", "SourceStats"]
