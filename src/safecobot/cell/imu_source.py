"""The coworker's IMU stream (``docs/imu-stream.md``) as the loop's :class:`~.sources.ImuSource`.

An :class:`~safecobot.interfaces.imu.ImuReceiver` bound to ``udp://BIND:PORT`` collects the samples
on its own thread; the cell's mapping says which sensor id is worn on which body segment
(``chest``, ``upper_arm_left``, ``forearm_left``, ``upper_arm_right``, ``forearm_right``: the names
of :data:`safecobot.sim.THESIS_IMUS`, the order the perception expects, sites
:data:`safecobot.sim.IMU_SITES`). :meth:`ImuStreamSource.poll` assembles one
:class:`~.sources.ImuSample` from every segment's newest sample (highest sequence number) once
each segment has been heard from and any of them has a new one:

* ``quat_wxyz`` (k, 4): each sensor's orientation in its reference frame, rows in segment order;
* ``time``: the *oldest* row's sample time on the loop's clock (each sensor's clock mapped with
  :mod:`.device_clock`), so that one sensor that stops makes the whole set stale;
* ``received``: the loop clock when the newest row arrived; ``device_time`` the oldest row's own
  stamp; ``index`` counts the assembled samples.

Lost, reordered and repeated datagrams are the receiver's business (a late sample never replaces a
newer one); its counters are reported in :meth:`ImuStreamSource.stats`. IMUs are not safety sensors.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable

import numpy as np

from ..errors import ConfigurationError
from ..interfaces.imu import THESIS_SENSOR_IDS, ImuReceiver
from ..sim import THESIS_IMUS
from .addresses import DeviceAddress
from .device_clock import DeviceClock
from .source_stats import LatencyLog, SourceStats
from .sources import ImuSample

log = logging.getLogger(__name__)

#: Body segments in the perception's row order (the twin's IMU names).
IMU_SEGMENTS = tuple(s.name for s in THESIS_IMUS)
#: Sensor id on each segment when a cell names none (the thesis' ids, which the twin's stream uses).
DEFAULT_MAPPING = tuple((name, THESIS_SENSOR_IDS[name]) for name in IMU_SEGMENTS)
#: Offset window of each sensor's clock [samples] (0.64 s at 100 Hz).
IMU_CLOCK_WINDOW = 64


def checked_mapping(mapping: Iterable[tuple[str, int]] | dict | None) -> tuple[tuple[str, int], ...]:
    """The segment -> sensor id mapping in :data:`IMU_SEGMENTS` order.

    Raises
    ------
    ConfigurationError
        A segment that is not one of :data:`IMU_SEGMENTS`, a missing or repeated one, or an id that
        is not an int in 0..65535 or is worn twice.
    """
    if mapping is None or (not isinstance(mapping, dict) and not tuple(mapping)):
        return DEFAULT_MAPPING
    pairs = list(mapping.items()) if isinstance(mapping, dict) else list(mapping)
    known = ", ".join(IMU_SEGMENTS)
    seen: dict[str, int] = {}
    for pair in pairs:
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2):
            raise ConfigurationError(f"IMU mapping entries must be (segment, sensor id) pairs, got {pair!r}")
        segment, sid = pair
        if segment not in IMU_SEGMENTS:
            raise ConfigurationError(f"IMU mapping: unknown body segment {segment!r}; the segments are {known}")
        if segment in seen:
            raise ConfigurationError(f"IMU mapping: segment {segment!r} appears twice")
        if isinstance(sid, bool) or not isinstance(sid, int) or not 0 <= sid <= 0xFFFF:
            raise ConfigurationError(
                f"IMU mapping: the sensor id of {segment!r} must be an int in 0..65535, got {sid!r}"
            )
        seen[segment] = sid
    missing = [s for s in IMU_SEGMENTS if s not in seen]
    if missing:
        raise ConfigurationError(f"IMU mapping: no sensor id for {', '.join(missing)} (every one of {known} needs one)")
    ids = list(seen.values())
    if len(set(ids)) != len(ids):
        twice = sorted({i for i in ids if ids.count(i) > 1})
        raise ConfigurationError(f"IMU mapping: sensor id {twice[0]} is worn on two segments")
    return tuple((s, seen[s]) for s in IMU_SEGMENTS)


class ImuStreamSource:
    """The loop's IMU source over the UDP stream (see the module docstring).

    Parameters
    ----------
    address : DeviceAddress
        ``udp://BIND:PORT``: the address and port this PC listens on.
    mapping : iterable of (segment, sensor id), optional
        Which sensor is worn on which segment (default ids 1..5 in segment order, as the twin's
        stream sends them); see :func:`checked_mapping`.
    clock : callable
        The loop's clock [s] (``Robot.time``); the receiver stamps arrivals with it.
    stale_after : float
        Age [s] beyond which the newest set no longer describes the coworker.
    rate_hz : float
        Nominal rate of the stream [Hz].

    Raises
    ------
    ConfigurationError
        A bad mapping or setting, or an address that cannot be bound (the port is in use, the
        address is not this machine's).

    Attributes
    ----------
    names : tuple of str
        The segments, row order of the samples (:data:`IMU_SEGMENTS`).
    sensor_ids : tuple of int
        The sensor id of each row.
    """

    def __init__(
        self,
        address: DeviceAddress,
        mapping: Iterable[tuple[str, int]] | dict | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
        stale_after: float = 0.1,
        rate_hz: float = 100.0,
    ) -> None:
        if not isinstance(address, DeviceAddress) or address.scheme != "udp":
            raise ConfigurationError(f"an IMU stream source needs a udp:// address, got {address!r}")
        pairs = checked_mapping(mapping)
        for name, v in (("stale_after", stale_after), ("rate_hz", rate_hz)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigurationError(f"IMU {name} must be a finite number > 0, got {v!r}")
        if not callable(clock):
            raise ConfigurationError(f"clock must be callable, got {type(clock).__name__}")
        self.address, self.clock = address, clock
        self.names = tuple(s for s, _ in pairs)
        self.sensor_ids = tuple(i for _, i in pairs)
        self.stale_after, self.rate_hz = float(stale_after), float(rate_hz)
        k = len(pairs)
        self._clocks = [DeviceClock(IMU_CLOCK_WINDOW) for _ in range(k)]
        self._arrival = np.full(k, -math.inf)  # receive time of each row's newest sample (loop clock)
        self._times = np.zeros(k)  # each row's sample time on the loop clock
        self._stamps = np.zeros(k)  # each row's sensor time
        self._quat = np.zeros((k, 4))
        self._named: set[int] = set()
        self._latency = LatencyLog()
        self._latest: ImuSample | None = None
        self._unseen = False
        self._count = 0
        self.delivered = self.late = 0
        self._rx = ImuReceiver(address.host, address.port, clock=clock)  # binds: ConfigurationError if it cannot
        try:
            self._rx.start()
        except BaseException:
            self._rx.close()
            raise

    @property
    def port(self) -> int:
        """The bound UDP port."""
        return self._rx.port

    # ------------------------------------------------------------------ assembling
    def _update(self) -> None:
        """Take every row's newest sample; make a new set if any row has a new one and all have one."""
        rx, changed = self._rx, False
        for i, sid in enumerate(self.sensor_ids):
            st = rx.stats(sid)
            if st is None or st.receive_time == self._arrival[i]:
                continue
            changed = True
            if i not in self._named and st.name != self.names[i]:
                log.info("IMU stream: sensor %d on %s calls itself %r", sid, self.names[i], st.name)
            self._named.add(i)
            self._arrival[i] = st.receive_time
            self._stamps[i] = st.latest.sensor_time
            self._times[i] = self._clocks[i].stamp(st.latest.sensor_time, st.receive_time)
            self._quat[i] = st.latest.quat_wxyz
            latency = st.receive_time - self._times[i]
            self._latency.add(latency)
            if latency > self.stale_after:
                self.late += 1
        if not changed or not np.isfinite(self._arrival).all():
            return
        oldest = int(np.argmin(self._times))
        quat = self._quat.copy()
        quat.setflags(write=False)
        self._latest = ImuSample(
            quat, float(self._times[oldest]), float(self._arrival.max()), float(self._stamps[oldest]), self._count
        )
        self._count += 1
        self._unseen = True

    # ------------------------------------------------------------------ ImuSource
    def poll(self, now: float) -> ImuSample | None:
        """The newest set that arrived since the previous poll, or None (never blocks)."""
        self._update()
        if not self._unseen:
            return None
        self._unseen = False
        self.delivered += 1
        return self._latest

    def latest(self) -> ImuSample | None:
        """The newest set so far (None until every segment has been heard from)."""
        self._update()
        return self._latest

    def stats(self) -> SourceStats:
        every = self._rx.all_stats().values()
        mine = [s for s in every if s.sensor_id in self.sensor_ids]
        return SourceStats(
            received=sum(s.received for s in mine),
            delivered=self.delivered,
            superseded=max(0, self._count - self.delivered - int(self._unseen)),
            lost=sum(s.lost for s in mine),
            late=self.late,
            rejected=self._rx.malformed,
            reconnects=0,
            latency_ms_p50=self._latency.percentile_ms(50),
            latency_ms_p99=self._latency.percentile_ms(99),
            last_error="" if self._rx.malformed == 0 else f"{self._rx.malformed} malformed datagrams",
        )

    def close(self) -> None:
        """Stop the receiver's thread and close its socket (idempotent)."""
        self._rx.close()

    def __enter__(self) -> ImuStreamSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ImuStreamSource({self.address}, segments={len(self.names)}, sets={self._count})"


__all__ = ["DEFAULT_MAPPING", "IMU_SEGMENTS", "ImuStreamSource", "checked_mapping"]
