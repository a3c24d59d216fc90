"""What the cell's loop asks of its sensors: the newest sample, when it was taken, how old it is.

A :class:`ScanSource` delivers 2-D laser scans (the twin's :class:`~safecobot.sim.LaserScanner`,
or a SICK TiM over CoLa), an :class:`ImuSource` the orientations of the coworker's IMUs (the
twin's :class:`~safecobot.sim.ImuSet`, or the IMU UDP stream). The loop polls both once per
cycle with its own clock; a source never blocks the loop. Times are on the loop's clock
(``Robot.time()``: simulated time on the twin, seconds since the connection on a real cell); a
device's own time stamp is kept beside it in ``device_time``.

A sample older than the source's ``stale_after`` is stale: the loop then commands zero velocity
and never acts on it (:func:`age`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class ScanSample:
    """One laser scan.

    Attributes
    ----------
    ranges : ndarray, shape (m,)
        Measured range of each beam [m], beam order of the source's ``angles``; 0 = no echo.
    time : float
        When the scan was measured, on the loop's clock [s].
    received : float
        When it reached the loop, on the loop's clock [s] (``received - time`` is its latency).
    device_time : float
        The scanner's own time stamp [s] (the twin: simulation time; a TiM: its time since power-on).
    index : int
        The scanner's scan counter.
    """

    ranges: np.ndarray
    time: float
    received: float
    device_time: float
    index: int


@dataclass(frozen=True)
class ImuSample:
    """One reading of every IMU on the coworker.

    Attributes
    ----------
    quat_wxyz : ndarray, shape (k, 4)
        Orientation of each IMU in its reference frame (w, x, y, z), rows in the source's ``names``
        order (:data:`safecobot.sim.IMU_SITES`: chest, upper and lower arms).
    time, received, device_time, index
        As in :class:`ScanSample`.
    """

    quat_wxyz: np.ndarray
    time: float
    received: float
    device_time: float
    index: int


@runtime_checkable
class ScanSource(Protocol):
    """A 2-D laser scanner as the loop sees it.

    Attributes
    ----------
    angles : ndarray, shape (m,)
        Beam angles in the scanner frame [rad] (counter-clockwise from the scanner's x axis).
    rate_hz : float
        Nominal scan rate [Hz].
    stale_after : float
        Age [s] beyond which the newest scan no longer describes the cell.
    """

    angles: np.ndarray
    rate_hz: float
    stale_after: float

    def poll(self, now: float) -> ScanSample | None:
        """The newest scan that arrived since the previous poll, or None (never blocks)."""
        ...

    def latest(self) -> ScanSample | None:
        """The newest scan so far (None before the first)."""
        ...

    def close(self) -> None:
        """Stop the stream and release the device (idempotent)."""
        ...


@runtime_checkable
class ImuSource(Protocol):
    """The coworker's IMUs as the loop sees them.

    Attributes
    ----------
    names : tuple of str
        IMU names, row order of :attr:`ImuSample.quat_wxyz`.
    rate_hz : float
        Nominal sample rate [Hz].
    stale_after : float
        Age [s] beyond which the newest reading no longer describes the coworker.
    """

    names: tuple[str, ...]
    rate_hz: float
    stale_after: float

    def poll(self, now: float) -> ImuSample | None:
        """The newest reading that arrived since the previous poll, or None (never blocks)."""
        ...

    def latest(self) -> ImuSample | None:
        """The newest reading so far (None before the first)."""
        ...

    def close(self) -> None:
        """Stop the stream and release the device (idempotent)."""
        ...


def age(sample: ScanSample | ImuSample | None, now: float) -> float:
    """How old ``sample`` is at loop time ``now`` [s]; ``inf`` for no sample."""
    return math.inf if sample is None else float(now) - sample.time


def is_stale(source: ScanSource | ImuSource, now: float) -> bool:
    """True when the source's newest sample is older than its ``stale_after`` (or there is none)."""
    return age(source.latest(), now) > source.stale_after


__all__ = ["ImuSample", "ImuSource", "ScanSample", "ScanSource", "age", "is_stale"]
