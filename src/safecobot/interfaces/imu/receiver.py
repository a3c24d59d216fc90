"""``ImuReceiver``: receives the IMU stream, keeps each sensor's latest sample, counts what went wrong.

"Latest" means highest sequence number, not last to arrive: a sample that arrives after a newer
one (reordered) is reported but never replaces the newer one. Every sample carries the host's
monotonic receive time, so a consumer can always see how old a pose is (:meth:`ImuReceiver.age`,
:meth:`ImuReceiver.stale`, :meth:`ImuReceiver.fresh`) instead of silently reusing an old one.
"""

from __future__ import annotations

import collections
import logging
import math
import select
import socket
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ...errors import ConfigurationError, ImuStreamError, InputTypeError, StaleSampleError
from .._lifecycle import bind_error
from ._log import ThrottledLog
from .sender import resolve_udp
from .sequence import WINDOW, Arrival, SequenceTracker
from .wire import NORM_TOL, ImuSample, decode_datagram

log = logging.getLogger(__name__)

#: Receive buffer asked of the kernel [bytes] (Linux caps it at net.core.rmem_max): room for a
#: few seconds of the five-IMU stream if the consumer polls late.
RCVBUF = 1 << 22
#: Datagrams one drain reads at most (10 s of the five-IMU stream at 100 Hz).
MAX_DRAIN = 5000
_MAX_UDP = 65535  # read whole datagrams: an oversized one must fail the size check, not be cut silently


@dataclass(frozen=True, eq=False)
class ReceivedSample:
    """A sample as it arrived.

    Attributes
    ----------
    sample : ImuSample
    session : int
        Sender id from the datagram header.
    receive_time : float
        Host monotonic clock at reception [s] (``time.monotonic()`` unless the receiver got a clock).
    latency : float
        Host UNIX time at reception minus the datagram's send time [s]; meaningful across hosts
        only with synchronised clocks.
    late : bool
        True when it arrived after a newer sample of its sensor (it is not the latest).
    """

    sample: ImuSample
    session: int
    receive_time: float
    latency: float
    late: bool


@dataclass(frozen=True, eq=False)
class SensorStats:
    """One sensor's stream at one moment (a snapshot: later arrivals do not change it).

    Attributes
    ----------
    name : str
    sensor_id : int
    latest : ImuSample
        Sample with the highest sequence number of the current sender session.
    receive_time : float
        When ``latest`` arrived, host monotonic clock [s].
    latency : float
        ``latest``'s latency [s] (see :class:`ReceivedSample`).
    received, lost, reordered, duplicates, restarts : int
        See :class:`~.sequence.SequenceTracker`.
    """

    name: str
    sensor_id: int
    latest: ImuSample
    receive_time: float
    latency: float
    received: int
    lost: int
    reordered: int
    duplicates: int
    restarts: int


class _Sensor:
    """Mutable per-sensor state behind :class:`SensorStats`."""

    __slots__ = ("latency", "latest", "name", "receive_time", "sensor_id", "tracker")

    def __init__(self, name: str, sensor_id: int, window: int) -> None:
        self.name, self.sensor_id = name, sensor_id
        self.tracker = SequenceTracker(window)
        self.latest: ImuSample | None = None
        self.receive_time = -math.inf
        self.latency = math.nan

    def stats(self) -> SensorStats:
        """A snapshot; only called for sensors that have sent (a sensor is created by its first sample)."""
        t = self.tracker
        assert self.latest is not None
        return SensorStats(
            self.name,
            self.sensor_id,
            self.latest,
            self.receive_time,
            self.latency,
            t.received,
            t.lost,
            t.reordered,
            t.duplicates,
            t.restarts,
        )


class ImuReceiver:
    """Binds a UDP port and collects IMU samples from any number of senders and sensors.

    Parameters
    ----------
    host : str
        Address to bind (default ``"127.0.0.1"``; ``"0.0.0.0"`` for every interface).
    port : int
        UDP port; 0 picks a free one (read it back from :attr:`port`).
    expected : iterable of str
        Sensor names that should be streaming: until one has sent, :meth:`stale` lists it.
    norm_tol : float
        Allowed | |q| - 1 | of received quaternions (default :data:`~.wire.NORM_TOL`).
    window : int
        Sequence numbers remembered per sensor for the duplicate / reorder checks.
    max_pending : int
        Samples kept for the next :meth:`poll` (older ones are discarded first when a consumer
        polls too rarely; the per-sensor state and counters are kept regardless).
    clock : callable
        Host monotonic clock [s] for receive times (default ``time.monotonic``).

    Raises
    ------
    ConfigurationError
        A bad setting, or an address that cannot be bound (the port is in use, the host is not an
        address of this machine).

    Attributes
    ----------
    address : tuple
        The bound socket address (host, port); with ``port=0`` the free port the system chose.
    datagrams : int
        Datagrams read, good or bad.
    malformed : int
        Datagrams rejected (bad bytes, or a sensor id / name pair that contradicts an earlier one);
        each is logged (throttled) on the ``safecobot.interfaces.imu.receiver`` logger.

    Notes
    -----
    Use it either by calling :meth:`poll` / :meth:`wait` from one thread, or after :meth:`start`,
    which drains the socket in a background thread; every method is safe to call from any thread.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 0,
        *,
        expected: Iterable[str] = (),
        norm_tol: float = NORM_TOL,
        window: int = WINDOW,
        max_pending: int = 8192,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        expected = tuple(expected)
        if not all(isinstance(n, str) for n in expected):
            raise ConfigurationError(f"expected must be sensor names (str), got {expected!r}")
        if isinstance(max_pending, bool) or not (isinstance(max_pending, int) and max_pending >= 1):
            raise ConfigurationError(f"max_pending must be an int >= 1, got {max_pending!r}")
        if isinstance(norm_tol, bool) or not (isinstance(norm_tol, (int, float)) and 0.0 <= norm_tol < 1.0):
            raise ConfigurationError(f"norm_tol must be a number in [0, 1), got {norm_tol!r}")
        SequenceTracker(window)  # validates window
        self.expected, self.norm_tol, self.window, self.clock = expected, float(norm_tol), window, clock
        family, address = resolve_udp(host, port)
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF)
            self._sock.bind(address)
        except OSError as exc:
            self._sock.close()
            raise bind_error(address[:2], exc, "UDP") from exc
        self._sock.setblocking(False)
        self.address = self._sock.getsockname()
        self._sensors: dict[str, _Sensor] = {}
        self._ids: dict[int, str] = {}
        self._pending: collections.deque[ReceivedSample] = collections.deque(maxlen=max_pending)
        self.datagrams = 0
        self.malformed = 0
        self._warn = ThrottledLog(log)
        self._lock = threading.RLock()
        self._arrived = threading.Condition(self._lock)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._closed = False

    @property
    def port(self) -> int:
        """The bound UDP port."""
        return self.address[1]

    # ------------------------------------------------------------------ reception
    def poll(self) -> list[ReceivedSample]:
        """Samples that arrived since the last call, in arrival order, duplicates left out; never blocks.

        Without a background thread this reads every datagram waiting on the socket first.
        Bad datagrams are counted in :attr:`malformed` and logged, never raised.
        """
        with self._lock:
            if self._thread is None and not self._closed:
                self._drain()
            out = list(self._pending)
            self._pending.clear()
            return out

    def wait(self, timeout: float) -> list[ReceivedSample]:
        """Like :meth:`poll`, but block up to ``timeout`` [s] until at least one sample has arrived
        (an empty list on timeout)."""
        deadline = time.monotonic() + max(0.0, float(timeout))
        while True:
            with self._lock:
                if self._thread is not None:
                    self._arrived.wait_for(lambda: self._pending or self._closed, max(0.0, deadline - time.monotonic()))
                    return self.poll()
            out = self.poll()
            left = deadline - time.monotonic()
            if out or left <= 0.0 or self._closed:
                return out
            try:
                select.select([self._sock], [], [], left)
            except (OSError, ValueError):  # closed by another thread meanwhile
                return out

    def _drain(self) -> int:
        """Read and file the waiting datagrams (caller holds the lock); returns how many.

        At most :data:`MAX_DRAIN` per call, so a flood cannot keep the lock (and a caller) forever.
        """
        n = 0
        while n < MAX_DRAIN:
            try:
                data = self._sock.recv(_MAX_UDP)
            except (BlockingIOError, InterruptedError):
                return n
            except OSError as exc:  # e.g. a port-unreachable report: nothing to read, not fatal
                self._warn.warning("IMU receiver on %s: recv failed: %s", self.address, exc)
                return n
            n += 1
            self._file(data, self.clock(), time.time())
        return n

    def _file(self, data: bytes, t_mono: float, t_wall: float) -> None:
        self.datagrams += 1
        try:
            datagram = decode_datagram(data, self.norm_tol)
            sensors = [self._sensor_for(s) for s in datagram.samples]
        except ImuStreamError as exc:
            self.malformed += 1
            self._warn.warning(
                "IMU receiver on %s: dropped a malformed datagram of %d bytes (%d so far): %s",
                self.address,
                len(data),
                self.malformed,
                exc,
            )
            return
        latency = t_wall - datagram.send_time
        for sample, sensor in zip(datagram.samples, sensors):
            sensor = sensor or self._new_sensor(sample)
            arrival = sensor.tracker.observe(datagram.session, sample.sequence)
            if arrival is Arrival.DUPLICATE:
                continue
            late = arrival is Arrival.LATE
            if not late:
                sensor.latest, sensor.receive_time, sensor.latency = sample, t_mono, latency
            self._pending.append(ReceivedSample(sample, datagram.session, t_mono, latency, late))
        self._arrived.notify_all()

    def _sensor_for(self, sample: ImuSample) -> _Sensor | None:
        """The sensor's state (None if new). A name / id pair contradicting an earlier one is an
        error (two senders sharing an id, a misconfigured bridge): two streams must not mix."""
        name, sid = sample.name, sample.sensor_id
        sensor, owner = self._sensors.get(name), self._ids.get(sid)
        if sensor is None and owner is None:
            return None
        if sensor is not None and sensor.sensor_id == sid:
            return sensor
        raise ImuStreamError(
            f"sensor {name!r} with id {sid} contradicts earlier samples ("
            + (f"{name!r} had id {sensor.sensor_id}" if sensor is not None else f"id {sid} belonged to {owner!r}")
            + ")"
        )

    def _new_sensor(self, sample: ImuSample) -> _Sensor:
        sensor = self._sensors[sample.name] = _Sensor(sample.name, sample.sensor_id, self.window)
        self._ids[sample.sensor_id] = sample.name
        return sensor

    # ------------------------------------------------------------------ state
    @property
    def sensors(self) -> tuple[str, ...]:
        """Names of the sensors heard from, in order of first arrival."""
        with self._lock:
            return tuple(self._sensors)

    def _lookup(self, sensor: str | int) -> _Sensor | None:
        if isinstance(sensor, str):
            return self._sensors.get(sensor)
        if isinstance(sensor, int) and not isinstance(sensor, bool):
            name = self._ids.get(sensor)
            return None if name is None else self._sensors[name]
        raise InputTypeError(f"sensor must be a name (str) or an id (int), got {type(sensor).__name__}")

    def stats(self, sensor: str | int) -> SensorStats | None:
        """Snapshot of one sensor (by name or id); None if it never sent."""
        with self._lock:
            s = self._lookup(sensor)
            return None if s is None else s.stats()

    def all_stats(self) -> dict[str, SensorStats]:
        """Snapshots of every sensor heard from, by name."""
        with self._lock:
            return {name: s.stats() for name, s in self._sensors.items()}

    def latest(self, sensor: str | int) -> ImuSample | None:
        """The sensor's sample with the highest sequence number (None if none): check its :meth:`age`."""
        with self._lock:
            s = self._lookup(sensor)
            return None if s is None else s.latest

    def age(self, sensor: str | int, now: float | None = None) -> float:
        """Seconds since the sensor's latest sample arrived (host monotonic clock); inf if none did."""
        with self._lock:
            s = self._lookup(sensor)
            t = -math.inf if s is None else s.receive_time
        return (self.clock() if now is None else float(now)) - t

    def stale(self, max_age: float, now: float | None = None) -> tuple[str, ...]:
        """Names of the sensors without a sample younger than ``max_age`` [s]: those heard from whose
        latest arrival is older, and the ``expected`` ones never heard from."""
        now = self.clock() if now is None else float(now)
        with self._lock:
            names = list(self._sensors) + [n for n in self.expected if n not in self._sensors]
            return tuple(n for n in names if self.age(n, now) > max_age)

    def fresh(self, sensor: str | int, max_age: float, now: float | None = None) -> ImuSample:
        """The latest sample of ``sensor``, if it arrived less than ``max_age`` [s] ago.

        Raises
        ------
        StaleSampleError
            No sample, or the latest is older than ``max_age``: the consumer must not use an old pose.
        """
        with self._lock:
            sample = self.latest(sensor)
            age = self.age(sensor, now)
        if sample is None:
            raise StaleSampleError(f"no sample of IMU {sensor!r} has arrived")
        if age > max_age:
            raise StaleSampleError(
                f"latest sample of IMU {sensor!r} (seq {sample.sequence}) arrived {age:.3f} s ago, "
                f"more than the allowed {max_age:g} s"
            )
        return sample

    # ------------------------------------------------------------------ background mode and lifetime
    def start(self) -> ImuReceiver:
        """Drain the socket in a daemon thread from now on (:meth:`poll` then only hands over samples)."""
        with self._lock:
            if self._closed:
                raise ImuStreamError("the IMU receiver is closed")
            if self._thread is None:
                self._stop.clear()
                self._thread = threading.Thread(target=self._run, name=f"imu-receiver-{self.port}", daemon=True)
                self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._sock], [], [], 0.05)  # wake up now and then to see _stop
            except (OSError, ValueError):  # socket closed under us
                return
            if ready:
                with self._lock:
                    if not self._closed:
                        self._drain()

    def stop(self) -> None:
        """End background mode (the socket stays open; :meth:`poll` drains it again)."""
        thread = self._thread
        if thread is not None:
            self._stop.set()
            thread.join()
            with self._lock:
                self._thread = None

    def close(self) -> None:
        """Stop the background thread, if any, and close the socket (idempotent)."""
        self.stop()
        with self._lock:
            if not self._closed:
                self._closed = True
                self._sock.close()
                self._arrived.notify_all()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> ImuReceiver:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"ImuReceiver(on={self.address}, sensors={list(self.sensors)}, datagrams={self.datagrams}, "
            f"malformed={self.malformed}{', closed' if self._closed else ''})"
        )
