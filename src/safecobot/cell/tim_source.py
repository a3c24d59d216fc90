"""A SICK TiM5xx as the loop's :class:`~.sources.ScanSource`: its scan stream read on a thread of its own.

Opening (:class:`TimScanSource`): connect, read the device's identity and state, take one scan
(``sRN LMDscandata``) and check its beam layout against the configured model - TiM551: 271 beams at
1 deg, TiM561/571: 811 beams at 0.3333 deg, both from SICK -45 deg (ROS -135 deg) over 270 deg, so
that the perception's angles are the device's - then subscribe (``sEN LMDscandata 1``) and start the
reader thread. Any failure closes what was opened and raises.

The reader turns every ``sSN LMDscandata`` telegram into a :class:`~.sources.ScanSample`: ranges in
metres (0 = no echo, as on the wire), beam order of :attr:`TimScanSource.angles` (scanner frame,
counter-clockwise from the middle beam), ``device_time`` the scanner's end-of-scan stamp (µs since
power-on, unwrapped, in s), ``time`` that stamp on the loop's clock (:mod:`.device_clock`: the
offset from the smallest observed delay, so the scanner's own processing delay and any queueing
count as latency), ``received`` the loop clock at arrival. :meth:`TimScanSource.poll` hands the
newest unseen scan over without blocking.

A stream that breaks or stays silent for ``reconnect_after`` seconds is opened again (with a
backoff up to 2 s) until :meth:`TimScanSource.close`; meanwhile the newest scan ages and the loop,
seeing it stale, stands still. A scan whose layout differs from the checked one (the device was
reconfigured) is rejected, never delivered.

The TiM5xx is a measuring device, not a safety sensor: the cell's protective stop is the robot's.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable

import numpy as np

from ..errors import (
    ConfigurationError,
    DeviceConnectionError,
    DeviceError,
    DeviceTimeoutError,
    ProtocolError,
    StaleScanError,
    TelegramError,
)
from ..interfaces.sick import Dialect, TimClient, TimScan
from .addresses import DeviceAddress
from .device_clock import DeviceClock
from .source_stats import LatencyLog, SourceStats
from .sources import ScanSample

log = logging.getLogger(__name__)

#: Model -> (beams, angular step [deg]); every TiM5xx starts at SICK -45 deg and spans 270 deg.
TIM_LAYOUTS = {"TiM551": (271, 1.0), "TiM561": (811, 0.3333), "TiM571": (811, 0.3333)}
#: First beam of a TiM5xx, SICK angle [deg].
TIM_START_DEG = -45.0
#: Tolerance of the layout check [deg] (telegrams carry 1/10000 deg).
ANGLE_TOL_DEG = 1e-3
#: The device's µs counters wrap after 2**32 µs [s].
TIM_CLOCK_WRAP = 2.0**32 * 1e-6
#: How long one read of the stream waits [s] (bounds how soon close() returns).
READ_TIMEOUT = 0.2
#: Backoff between reconnection attempts [s]: doubles from the first to the last.
BACKOFF = (0.2, 2.0)


def layout_of(scan: TimScan) -> tuple[int, float, float]:
    """(beams, angular step [deg], first angle, SICK [deg]) of a scan."""
    return scan.n_beams, float(scan.angular_step_deg), float(scan.start_angle_sick_deg)


def check_layout(model: str, scan: TimScan, device: str, ident: str = "") -> None:
    """Raise ConfigurationError unless ``scan`` has ``model``'s full 270 deg beam layout.

    ``device`` names the scanner in the message (its address), ``ident`` its DeviceIdent type.
    """
    if model not in TIM_LAYOUTS:
        raise ConfigurationError(f"scanner model must be one of {', '.join(TIM_LAYOUTS)}, got {model!r}")
    beams, step = TIM_LAYOUTS[model]
    n, got_step, start = layout_of(scan)
    if n == beams and abs(got_step - step) < ANGLE_TOL_DEG and abs(start - TIM_START_DEG) < ANGLE_TOL_DEG:
        return
    said = f" (it says it is a {ident})" if ident else ""
    raise ConfigurationError(
        f"scanner model {model!r} sends {beams} beams at {step:g} deg from {TIM_START_DEG - 90:g} deg; the scanner "
        f"at {device}{said} sends {n} beams at {got_step:g} deg from {start - 90:g} deg (ROS angles): set the "
        "cell's scanner model to the device's, or restore its full 270 deg output range (LMPoutputRange)"
    )


class TimScanSource:
    """The loop's scan source over a TiM5xx's stream (see the module docstring).

    Parameters
    ----------
    address : DeviceAddress
        The scanner (``tim://HOST:PORT``).
    model : str
        ``"TiM551"``, ``"TiM561"`` or ``"TiM571"``: the beam layout the device must send.
    clock : callable
        The loop's clock [s] (``Robot.time``); read on the reader thread at each arrival.
    stale_after : float
        Age [s] beyond which the newest scan no longer describes the cell.
    dialect : Dialect
        Dialect of the requests (the device answers in the one it is set to; the factory sets CoLa A).
    timeout : float
        Time to wait for a reply while opening [s].
    connect_timeout : float
        Time to wait for the TCP connection [s] (also of each reconnection).
    reconnect_after : float
        Silence [s] after which the stream is opened again.

    Raises
    ------
    ConfigurationError
        A bad setting, or a device whose beam layout is not the model's.
    DeviceConnectionError, DeviceTimeoutError
        The scanner cannot be reached, or does not answer (the message names its address).
    DeviceError
        It refused a request or reports an error state (``SCdevicestate`` 2).

    Attributes
    ----------
    angles : ndarray, shape (m,)
        Beam angles in the scanner frame [rad], -3 pi/4 ... +3 pi/4 (read-only), from the device.
    rate_hz : float
        The scan frequency the device reports [Hz] (15 on a TiM5xx).
    ident : str
        The device's DeviceIdent type (e.g. ``"TiM561"``).
    """

    def __init__(
        self,
        address: DeviceAddress,
        model: str = "TiM571",
        *,
        clock: Callable[[], float] = time.monotonic,
        stale_after: float = 0.25,
        dialect: Dialect = Dialect.COLA_A,
        timeout: float = 2.0,
        connect_timeout: float = 3.0,
        reconnect_after: float = 1.0,
    ) -> None:
        if not isinstance(address, DeviceAddress) or address.scheme != "tim":
            raise ConfigurationError(f"a TiM scan source needs a tim:// address, got {address!r}")
        if model not in TIM_LAYOUTS:
            raise ConfigurationError(f"scanner model must be one of {', '.join(TIM_LAYOUTS)}, got {model!r}")
        if not callable(clock):
            raise ConfigurationError(f"clock must be callable, got {type(clock).__name__}")
        for name, v in (("stale_after", stale_after), ("reconnect_after", reconnect_after)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigurationError(f"{name} must be a finite number > 0 s, got {v!r}")
        self.address, self.model, self.clock = address, model, clock
        self.stale_after, self.reconnect_after = float(stale_after), float(reconnect_after)
        self._dialect, self._timeout, self._connect_timeout = dialect, timeout, connect_timeout
        self._client: TimClient | None = self._new_client()  # checks the settings
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.ident = ""
        self._clock_map = DeviceClock(wrap=TIM_CLOCK_WRAP)
        self._latency = LatencyLog()
        self._latest: ScanSample | None = None
        self._unseen: ScanSample | None = None
        self._counter: int | None = None  # the device's last uint16 scan counter
        self._index = 0  # the device's scan counter, unwrapped
        self._last_arrival = -math.inf  # loop clock
        self.received = self.delivered = self.superseded = self.lost = self.late = self.rejected = 0
        self.reconnects = 0
        self.last_error = ""
        try:
            self._open(self._client)
        except BaseException:
            self._client.close()
            self._client = None
            raise
        self._thread = threading.Thread(target=self._run, name=f"tim-source-{address.port}", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ opening
    def _new_client(self) -> TimClient:
        return TimClient(
            self.address.host,
            self.address.port,
            dialect=self._dialect,
            timeout=self._timeout,
            connect_timeout=self._connect_timeout,
        )

    def _open(self, client: TimClient) -> None:
        where = str(self.address)
        try:
            client.connect()
            self.ident, _ = client.device_ident()
            state = client.device_state()
            if state == 2:
                raise DeviceError(f"the scanner at {where} ({self.ident}) reports an error state (SCdevicestate 2)")
            first = client.poll()
        except (DeviceConnectionError, DeviceTimeoutError) as exc:
            raise type(exc)(f"scanner at {where}: {exc}") from None
        except ProtocolError as exc:
            raise DeviceConnectionError(f"scanner at {where} does not speak SOPAS CoLa as a TiM5xx: {exc}") from None
        check_layout(self.model, first, where, self.ident)
        if self.ident != self.model:
            log.info(
                "scanner at %s says it is a %s; the cell names a %s (same beam layout)", where, self.ident, self.model
            )
        self._layout = layout_of(first)
        angles = np.array(first.angles_rad, dtype=float)
        angles.setflags(write=False)
        self.angles = angles
        self.rate_hz = float(first.frequency_hz) if first.frequency_hz > 0 else 15.0
        try:
            client.start_stream()
        except (DeviceConnectionError, DeviceTimeoutError) as exc:
            raise type(exc)(f"scanner at {where}: {exc}") from None

    def _reconnect(self) -> TimClient:
        client = self._new_client()
        try:
            client.connect()
            client.start_stream()
        except BaseException:
            client.close()
            raise
        self.reconnects += 1
        # A new connection may be a rebooted device: its clock and counters started again.
        self._clock_map = DeviceClock(wrap=TIM_CLOCK_WRAP)
        self._counter = None
        log.info("scanner at %s: stream open again (reconnection %d)", self.address, self.reconnects)
        return client

    # ------------------------------------------------------------------ the reader thread
    def _drop(self, why: str) -> None:
        self.last_error = why
        client, self._client = self._client, None
        if client is not None:
            client.close()

    def _run(self) -> None:
        backoff = BACKOFF[0]
        try:
            while not self._stop.is_set():
                client = self._client
                try:
                    if client is None:
                        client = self._client = self._reconnect()
                        backoff = BACKOFF[0]
                        self._last_arrival = self.clock()
                    scan = client.read_scan(READ_TIMEOUT)
                except StaleScanError:
                    if self.clock() - self._last_arrival > self.reconnect_after:
                        log.warning(
                            "scanner at %s: no scan for %.1f s; opening the stream again",
                            self.address,
                            self.reconnect_after,
                        )
                        self._drop(f"no scan for {self.reconnect_after:g} s")
                    continue
                except TelegramError as exc:
                    self.rejected += 1
                    self.last_error = f"malformed scan telegram: {exc}"
                    log.warning("scanner at %s: %s", self.address, self.last_error)
                    continue
                except (DeviceConnectionError, DeviceTimeoutError, DeviceError, ProtocolError) as exc:
                    if client is not None or not self.last_error.startswith("reconnecting"):
                        log.warning("scanner at %s: %s; reconnecting", self.address, exc)
                    self._drop(f"reconnecting: {exc}")
                    self._stop.wait(backoff)
                    backoff = min(2.0 * backoff, BACKOFF[1])
                    continue
                self._deliver(scan, self.clock())
        except Exception:  # a bug must not pass silently: the source goes stale and the loop stands still
            log.exception("scanner at %s: the reader thread failed; no more scans", self.address)
            self.last_error = "reader thread failed (see the log)"
        finally:
            self._drop(self.last_error)

    def _deliver(self, scan: TimScan, received: float) -> None:
        self.received += 1
        self._last_arrival = received
        if layout_of(scan) != self._layout:
            self.rejected += 1
            self.last_error = (
                f"a scan of {scan.n_beams} beams at {scan.angular_step_deg:g} deg (the device was reconfigured)"
            )
            log.error("scanner at %s: rejected %s", self.address, self.last_error)
            return
        if self._counter is not None:
            gap = (scan.scan_counter - self._counter) & 0xFFFF
            self.lost += max(0, gap - 1)
            self._index += max(1, gap)
        elif self._latest is not None:  # the first scan after a reconnection
            self._index += 1
        self._counter = scan.scan_counter
        c = self._clock_map
        end = c.unwrap(scan.time_since_startup_us * 1e-6)
        sent = end + ((scan.time_of_transmission_us - scan.time_since_startup_us) & 0xFFFFFFFF) * 1e-6
        t = c.stamp(end, received, sent)
        latency = received - t
        self._latency.add(latency)
        if latency > self.stale_after:
            self.late += 1
        ranges = np.array(scan.ranges_m, dtype=float)
        ranges.setflags(write=False)
        sample = ScanSample(ranges, t, received, end, self._index)
        with self._lock:
            if self._unseen is not None:
                self.superseded += 1
            self._unseen = self._latest = sample

    # ------------------------------------------------------------------ ScanSource
    def poll(self, now: float) -> ScanSample | None:
        """The newest scan that arrived since the previous poll, or None (never blocks)."""
        with self._lock:
            sample, self._unseen = self._unseen, None
        if sample is not None:
            self.delivered += 1
        return sample

    def latest(self) -> ScanSample | None:
        """The newest scan so far (None before the first)."""
        return self._latest

    @property
    def running(self) -> bool:
        """True while the reader thread runs (until :meth:`close`, or a failure it logged)."""
        return self._thread is not None and self._thread.is_alive()

    def stats(self) -> SourceStats:
        return SourceStats(
            self.received,
            self.delivered,
            self.superseded,
            self.lost,
            self.late,
            self.rejected,
            self.reconnects,
            self._latency.percentile_ms(50),
            self._latency.percentile_ms(99),
            self.last_error,
        )

    def close(self) -> None:
        """Stop the reader, unsubscribe (``sEN LMDscandata 0``, best effort) and close (idempotent)."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(READ_TIMEOUT + self._connect_timeout + 1.0)
        client, self._client = self._client, None
        if client is not None:
            client.close()

    def __enter__(self) -> TimScanSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"TimScanSource({self.address}, {self.model}, received={self.received}, running={self.running})"


__all__ = ["ANGLE_TOL_DEG", "TIM_LAYOUTS", "TimScanSource", "check_layout", "layout_of"]
