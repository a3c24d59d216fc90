"""Per-sensor sequence bookkeeping: which arrivals are new, late, repeated or lost (uint32, wrapping).

Sequence numbers are compared with serial-number arithmetic (RFC 1982): ``b`` is newer than ``a``
when ``(b - a) mod 2**32`` lies in 1 .. 2**31 - 1, so the counters stay right across the wrap
from 2**32 - 1 to 0. A tracker remembers which of the last ``window`` numbers arrived, which
separates a late packet (reordered) from a repeated one (duplicate).
"""

from __future__ import annotations

import enum

from ...errors import ConfigurationError
from .wire import SEQUENCE_MODULUS

_HALF = SEQUENCE_MODULUS // 2
#: Default memory of a tracker [samples]: 10 s at 100 Hz.
WINDOW = 1024


def sequence_delta(a: int, b: int) -> int:
    """Signed distance from sequence number ``b`` to ``a``, -2**31 .. 2**31 - 1 (> 0: ``a`` is newer)."""
    d = (a - b) % SEQUENCE_MODULUS
    return d - SEQUENCE_MODULUS if d >= _HALF else d


class Arrival(enum.Enum):
    """What one arriving sample is, relative to those before it from the same sensor."""

    #: The first sample of the sensor (or of a new sender session): it is the latest.
    FIRST = "first"
    #: Newer than every sample before it: it is the latest.
    NEWER = "newer"
    #: Older than one already received and not seen before: reordered; not the latest.
    LATE = "late"
    #: Its sequence number arrived already: dropped.
    DUPLICATE = "duplicate"


class SequenceTracker:
    """Counters of one sensor's stream.

    Parameters
    ----------
    window : int
        How many sequence numbers behind the newest one are remembered. A late sample older
        than that counts as reordered without a duplicate check and without correcting ``lost``.

    Attributes
    ----------
    received : int
        Samples accepted (first, newer and late ones; not duplicates).
    lost : int
        Sequence numbers skipped and not (yet) arrived. A late arrival takes its number back off.
    reordered : int
        Samples that arrived after a newer one.
    duplicates : int
        Samples whose sequence number had arrived already.
    restarts : int
        Times the sender session changed (the sender restarted; its numbering starts afresh).
    newest : int or None
        Highest sequence number received in the current session.
    """

    def __init__(self, window: int = WINDOW) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ConfigurationError(f"window must be an int >= 1, got {window!r}")
        self.window = window
        self.received = self.lost = self.reordered = self.duplicates = self.restarts = 0
        self.session: int | None = None
        self.newest: int | None = None
        self._seen = 0  # bit i: newest - i arrived
        self._covered = 0  # numbers from the session's first arrival to newest (capped at window)

    def observe(self, session: int, sequence: int) -> Arrival:
        """Classify the arrival of ``sequence`` from sender ``session`` and update the counters."""
        newest = self.newest
        if session != self.session or newest is None:  # newest is None only before the first arrival
            if self.session is not None:
                self.restarts += 1
            self.session = session
            self._start(sequence)
            return Arrival.FIRST
        d = sequence_delta(sequence, newest)
        if d > 0:
            self.lost += d - 1
            self._seen = ((self._seen << d) | 1) & ((1 << self.window) - 1) if d < self.window else 1
            self._covered = min(self._covered + d, self.window)
            self.newest = sequence
            self.received += 1
            return Arrival.NEWER
        k = -d
        if k < self.window:
            if (self._seen >> k) & 1:
                self.duplicates += 1
                return Arrival.DUPLICATE
            self._seen |= 1 << k
            if k < self._covered:  # it was counted lost when a newer one skipped it
                self.lost -= 1
        self.reordered += 1
        self.received += 1
        return Arrival.LATE

    def _start(self, sequence: int) -> None:
        self.newest = sequence
        self._seen = 1
        self._covered = 1
        self.received += 1
