"""The twin's IMUs on the network: an IMU stream fed by the simulated coworker (``docs/imu-stream.md``).

:class:`ImuFeed` sends every reading of an :class:`~safecobot.sim.imus.ImuSet` through an
:class:`~safecobot.interfaces.imu.ImuSender`, one datagram per sensor (or one per instant), the
way a wireless IMU network would; optional seeded :class:`LinkFaults` drop, repeat, hold back
(reorder) and delay datagrams, and the feed's :class:`FaultLog` says exactly which, so a receiver
can be checked against it. :func:`stream_cell` runs a whole cell (robot holding its home pose,
coworker walking laps around the table) paced in real time and streams its five IMUs at 100 Hz.

The orientations are the twin's measured ones (noise, heading drift) in each sensor's reference
frame (tag ``Frame.SENSOR_REFERENCE``), float64, so they arrive bit for bit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import robots
from ..errors import ConfigurationError, InputTypeError, InputValueError, NonFiniteError
from ..interfaces.imu import ImuSender, sequence_delta
from ..interfaces.imu.sender import Datagram
from ._sensor_math import SampleClock
from .coworker import Coworker, table_laps
from .imus import ImuConfig, ImuReading, ImuSet
from .twin import PacingReport, RealTimePacer, TwinRobot


@dataclass(frozen=True)
class LinkFaults:
    """Seeded faults of a simulated network link, drawn per datagram.

    Attributes
    ----------
    drop : float
        Probability that a datagram is lost.
    duplicate : float
        Probability that a delivered datagram is sent twice.
    reorder : float
        Probability that a datagram is held back for ``reorder_by`` publishes, so later ones of
        its sensor overtake it.
    reorder_by : int
        Publishes a held-back datagram waits (>= 1).
    latency : float
        Delay added to every datagram [s]; a datagram leaves at the first publish (or
        :meth:`ImuFeed.flush`) at which it is due, so the delay is rounded up to the publish
        period (10 ms at 100 Hz).
    seed : int
        Seed of the draws (same seed, same faults).
    """

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    reorder_by: int = 2
    latency: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            p = getattr(self, name)
            if isinstance(p, bool) or not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
                raise ConfigurationError(f"{name} must be a probability in [0, 1], got {p!r}")
        if isinstance(self.reorder_by, bool) or not isinstance(self.reorder_by, int) or self.reorder_by < 1:
            raise ConfigurationError(f"reorder_by must be an int >= 1 (publishes), got {self.reorder_by!r}")
        if isinstance(self.latency, bool) or not (
            isinstance(self.latency, (int, float)) and math.isfinite(self.latency) and self.latency >= 0.0
        ):
            raise ConfigurationError(f"latency must be a finite number >= 0 s, got {self.latency!r}")


@dataclass
class FaultLog:
    """What the link did, sample by sample: (sensor name, sequence number) pairs.

    Attributes
    ----------
    dropped : list of (str, int)
        Samples whose datagram was dropped.
    duplicated : list of (str, int)
        Samples sent a second time (each extra copy once).
    held : list of (str, int)
        Samples whose datagram was held back to be reordered.
    reordered : list of (str, int)
        Samples that actually left after a newer sample of their sensor (ground truth of the order
        on the wire; a held-back sample whose overtakers were all dropped is not reordered).
    failed : list of (str, int)
        Samples whose send failed in the network stack (a transient error of the sender).
    sent : list of (str, int)
        Every sample that left, in the order it left, extra copies included.
    datagrams : int
        Datagrams handed to the sender, copies included.
    """

    dropped: list = field(default_factory=list)
    duplicated: list = field(default_factory=list)
    held: list = field(default_factory=list)
    reordered: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    sent: list = field(default_factory=list)
    datagrams: int = 0


@dataclass
class _Queued:
    release_tick: int
    release_time: float
    held: bool
    order: int
    datagram: Datagram
    copies: int


class ImuFeed:
    """Publishes an :class:`ImuSet`'s readings through an :class:`ImuSender`, with optional faults.

    Parameters
    ----------
    imus : ImuSet
        The twin's IMUs; each of their names needs a sensor id in ``sender.sensor_ids``.
    sender : ImuSender
    faults : LinkFaults, optional
        Faults to inject; None sends every datagram at once. May be replaced between publishes
        (e.g. ``feed.faults = None`` for a clean tail).
    clock : callable
        Host monotonic clock [s] for the latency (default ``time.monotonic``).
    """

    def __init__(
        self,
        imus: ImuSet,
        sender: ImuSender,
        *,
        faults: LinkFaults | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not isinstance(imus, ImuSet):
            raise InputTypeError(f"imus must be an ImuSet, got {type(imus).__name__}")
        if not isinstance(sender, ImuSender):
            raise InputTypeError(f"sender must be an ImuSender, got {type(sender).__name__}")
        if faults is not None and not isinstance(faults, LinkFaults):
            raise InputTypeError(f"faults must be a LinkFaults or None, got {type(faults).__name__}")
        missing = [n for n in imus.names if n not in sender.sensor_ids]
        if missing:
            raise ConfigurationError(
                f"the sender has no sensor id for IMU(s) {missing}; give it sensor_ids= covering {list(imus.names)}"
            )
        self.imus, self.sender, self.clock = imus, sender, clock
        self._faults: LinkFaults | None = None
        self.faults = faults
        self.log = FaultLog()
        self._queue: list[_Queued] = []
        self._tick = 0
        self._order = 0
        self._newest: dict[str, int] = {}

    @property
    def faults(self) -> LinkFaults | None:
        return self._faults

    @faults.setter
    def faults(self, faults: LinkFaults | None) -> None:
        if faults is not None and faults is not self._faults:
            self._rng = np.random.default_rng(faults.seed)
        self._faults = faults

    @property
    def pending(self) -> int:
        """Datagrams held back or delayed, not yet sent."""
        return len(self._queue)

    def sample(self, data) -> ImuReading | None:
        """Read and publish the IMUs if a sample is due at ``data.time``; the reading, or None."""
        if not self.imus.is_due(data.time):
            return None
        reading = self.imus.read(data)
        self.publish(reading)
        return reading

    def publish(self, reading) -> int:
        """Send one reading (``ImuReading``-like), after the faults; returns datagrams sent now
        (this reading's and earlier held-back ones that fell due)."""
        self._tick += 1
        datagrams = self.sender.pack_reading(reading)  # stamps each datagram's send time
        now = self.clock()  # after the stamp: the injected latency counts from it, however long packing took
        for d in datagrams:
            self._enqueue(d, now)
        return self._release(now, everything=False)

    def flush(self) -> int:
        """Send every datagram still held back or delayed; returns how many were sent.

        Waits until the last one's latency has passed first (at most ``faults.latency``), so no
        datagram leaves earlier than its latency allows.
        """
        if self._queue:
            wait = max(q.release_time for q in self._queue) - self.clock()
            if wait > 0.0:
                time.sleep(wait)
        return self._release(self.clock(), everything=True)

    def _enqueue(self, d: Datagram, now: float) -> None:
        f = self._faults
        copies, hold, latency = 1, 0, 0.0
        if f is not None:
            u_drop, u_dup, u_hold = self._rng.random(3)  # three draws per datagram: outcomes don't shift the stream
            if u_drop < f.drop:
                self.log.dropped.extend(d.samples)
                return
            copies = 2 if u_dup < f.duplicate else 1
            if u_hold < f.reorder:
                hold = f.reorder_by
                self.log.held.extend(d.samples)
            latency = f.latency
        self._order += 1
        self._queue.append(_Queued(self._tick + hold, now + latency, hold > 0, self._order, d, copies))

    def _release(self, now: float, everything: bool) -> int:
        due = [q for q in self._queue if everything or (q.release_tick <= self._tick and q.release_time <= now)]
        if not due:
            return 0
        self._queue = [
            q for q in self._queue if not (everything or (q.release_tick <= self._tick and q.release_time <= now))
        ]
        # Fresh datagrams before held-back ones due at the same publish: that is what makes a
        # datagram held for one publish arrive after its successor.
        due.sort(key=lambda q: (q.release_tick, q.held, q.order))
        sent = 0
        for q in due:
            for copy in range(q.copies):
                self.log.datagrams += 1
                if not self.sender.transmit(q.datagram):
                    self.log.failed.extend(q.datagram.samples)
                    continue
                sent += 1
                self._note_order(q.datagram, copy)
        return sent

    def _note_order(self, d: Datagram, copy: int) -> None:
        """Ground truth of the order on the wire: which samples left after a newer one."""
        self.log.sent.extend(d.samples)
        for name, seq in d.samples:
            if copy:
                self.log.duplicated.append((name, seq))
                continue
            newest = self._newest.get(name)
            if newest is None or sequence_delta(seq, newest) > 0:
                self._newest[name] = seq
            else:
                self.log.reordered.append((name, seq))


# ---------------------------------------------------------------------- the whole cell
def walking_coworker(duration: float, seed: int = 0) -> Coworker:
    """A coworker walking laps around the table at 1 m/s, pausing 1 s facing the robot after each,
    enough laps for ``duration`` [s]."""
    return Coworker(script=table_laps(duration), seed=seed)


@dataclass
class CellStream:
    """Outcome of :func:`stream_cell`.

    Attributes
    ----------
    readings : list of ImuReading
        Every reading published, in order (ground truth of what was sent).
    log : FaultLog
    pacing : PacingReport or None
        Cycles and missed deadlines of the real-time pacing (None when not paced).
    wall_time : float
        Wall-clock duration of the run [s].
    """

    readings: list
    log: FaultLog
    pacing: PacingReport | None
    wall_time: float


def stream_cell(
    sender: ImuSender,
    duration: float,
    *,
    seed: int = 0,
    faults: LinkFaults | None = None,
    realtime: bool = True,
    imu_config: ImuConfig = ImuConfig(),
    on_reading: Callable[[ImuReading], None] | None = None,
) -> CellStream:
    """Run the twin cell for ``duration`` simulated seconds and stream its IMUs through ``sender``.

    The iiwa 14 holds its home pose while the coworker walks laps around the table
    (:func:`walking_coworker`); every IMU sample (100 Hz by default, at simulation times 0,
    0.01, ... < ``duration``) is published through an :class:`ImuFeed`.

    Parameters
    ----------
    sender : ImuSender
    duration : float
        Simulated time [s], > 0.
    seed : int
        Seed of the coworker's sway and the IMU noise and drift.
    faults : LinkFaults, optional
        Injected link faults; the held-back datagrams are flushed at the end.
    realtime : bool
        Pace the loop to the wall clock (one IMU period per sample); False runs as fast as it can.
    imu_config : ImuConfig
    on_reading : callable, optional
        Called with each published reading (e.g. to poll a receiver in the same thread).
    """
    duration = float(duration)
    if not math.isfinite(duration):
        raise NonFiniteError(f"duration must be finite, got {duration}")
    if duration <= 0.0:
        raise InputValueError(f"duration must be > 0 s, got {duration}")
    twin = TwinRobot(robots.iiwa14("media_flange_electric"), coworker=walking_coworker(duration, seed), q0=robots.HOME)
    imus = ImuSet(twin.mj, imu_config, seed=seed)
    feed = ImuFeed(imus, sender, faults=faults)
    pacer = RealTimePacer(1.0 / imu_config.rate) if realtime else None
    readings = []
    wall0 = time.perf_counter()
    while twin.time() < duration - SampleClock.EPS:
        reading = feed.sample(twin.data)
        if reading is not None:
            readings.append(reading)
            if on_reading is not None:
                on_reading(reading)
        twin.step(imus.cycles_until_due(twin.time(), twin.period))
        if pacer is not None:
            pacer.wait()
    feed.flush()
    return CellStream(readings, feed.log, None if pacer is None else pacer.report, time.perf_counter() - wall0)
