"""The request/reply stream under :class:`~.client.KstClient`: socket, line framing, timeouts, resynchronisation.

:class:`KstTransport` is the bottom layer of the client (see the package docstring): it holds the
client's settings and the connection, and turns requests into replies.

* one TCP connection with ``TCP_NODELAY``; every write is one ``sendall``; a failed connect raises
  :class:`~safecobot.errors.DeviceConnectionError` (or :class:`~safecobot.errors.DeviceTimeoutError`
  when nothing answers within ``timeout``), a connection that breaks
  :class:`~safecobot.errors.ConnectionClosedError`;
* line framing with :class:`~.framing.LineSplitter`: several replies in one ``recv`` or one reply in
  several are both fine; empty lines (``getPin*``'s second line end) are skipped;
* a timeout on every read, raising :class:`~safecobot.errors.DeviceTimeoutError`; the reply it did
  not wait for is *owed*, and the next request first **resynchronises** (:meth:`KstTransport.resync`:
  drains the owed and any other late replies, then probes with ``getJointsPositions``);
* the final reply of a PTP trigger (``done``, ``interrupted`` or ``nak``, :class:`PendingMotion`) may
  arrive between any two other replies: it is recognised wherever it comes and recorded;
* requests the server's main thread would not answer now (during a motion or a servo mode) are
  refused at once with :class:`~safecobot.errors.KstStateError` instead of hanging.
"""

from __future__ import annotations

import contextlib
import logging
import math
import select
import socket
import time
from collections import deque
from dataclasses import dataclass
from typing import Self

import numpy as np

from ...errors import (
    ConfigurationError,
    ConnectionClosedError,
    DeviceConnectionError,
    DeviceTimeoutError,
    FramingError,
    KstNakError,
    KstReplyError,
    KstStateError,
)
from ...robots import iiwa14
from ...robots.model import RobotModel
from . import codec
from .framing import LineSplitter

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PendingMotion:
    """A PTP motion whose final reply (``done``, ``interrupted`` or ``nak``) has not arrived yet.

    Attributes
    ----------
    trigger : str
        The trigger sent (``doPTPinJS``, ``doPTP!inCS_...``).
    name : str
        Its KST name, for messages (``movePTPJointSpace``).
    target : str
        Where it goes, for messages (``to [0.1, ...] rad``).
    started : float
        ``time.monotonic()`` when the trigger was acknowledged [s].
    expected : float or None
        Its expected duration [s] (``None`` where it could not be computed).
    """

    trigger: str
    name: str
    target: str
    started: float
    expected: float | None


def _positive_seconds(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigurationError(f"{name} must be a finite number > 0 s, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ConfigurationError(f"{name} must be a finite number > 0 s, got {value!r}")
    return v


class KstTransport:
    """The client's settings, its connection and its request/reply primitives (see the module docstring).

    The parameters are :class:`~.client.KstClient`'s (documented there); all are checked here and
    raise :class:`~safecobot.errors.ConfigurationError`.
    """

    def __init__(
        self,
        host: str,
        port: int,
        *,
        model: RobotModel | None,
        timeout: float,
        motion_timeout: float,
        period: float,
        stale_after: float,
        ack_delay: float,
        nodelay: bool,
        stream_timeout: float | None = None,
    ) -> None:
        if not isinstance(host, str) or not host.strip():
            raise ConfigurationError(f"the KST host must be a non-empty host name or IP address, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, (int, np.integer)) or not 1 <= port <= 65535:
            raise ConfigurationError(f"the KST port must be an integer in 1..65535, got {port!r}")
        model = iiwa14() if model is None else model
        if not isinstance(model, RobotModel):
            raise ConfigurationError(f"model must be a RobotModel, got {type(model).__name__}")
        if model.n != 7:
            raise ConfigurationError(f"KST drives 7-joint robots; the model {model.name!r} has {model.n} joints")
        self.model = model
        self.host, self.port = host, int(port)
        self.timeout = _positive_seconds("timeout", timeout)
        self.motion_timeout = _positive_seconds("motion_timeout", motion_timeout)
        self.period = _positive_seconds("period", period)
        self.stale_after = _positive_seconds("stale_after", stale_after)
        #: Timeout of a streamed target's reply [s] (the servo modes' round trip): a control loop must
        #: learn within a few cycles that the robot stopped answering, not after the main-thread timeout.
        self.stream_timeout = (
            self.timeout if stream_timeout is None else _positive_seconds("stream_timeout", stream_timeout)
        )
        if isinstance(ack_delay, bool) or not (
            isinstance(ack_delay, (int, float)) and math.isfinite(ack_delay) and ack_delay >= 0
        ):
            raise ConfigurationError(f"ack_delay must be a finite number >= 0 s, got {ack_delay!r}")
        self.ack_delay = float(ack_delay)
        self.nodelay = bool(nodelay)
        self._init_state()

    def _init_state(self) -> None:
        """Set the state of this layer; each layer above extends it (and calls ``super()._init_state()``)."""
        self._sock: socket.socket | None = None
        self._splitter = LineSplitter()
        self._lines: deque[str] = deque()
        self._desynced = False
        self._owed = 0  # replies of requests that timed out, which may still come
        self.mode = "idle"
        self._motion: PendingMotion | None = None  # the pending PTP, until its final reply
        self._motion_result: str | None = None
        self._t0 = time.monotonic()
        self.resyncs = 0
        self.timeouts = 0
        self.requests = 0  # messages sent to the server (each a round trip but a "none"-feedback target)

    # ------------------------------------------------------------------ the connection
    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> Self:
        """Open the connection (``TCP_NODELAY`` unless ``nodelay`` is off); no-op if connected.

        Raises
        ------
        DeviceTimeoutError
            If nothing answers at ``host:port`` within ``timeout``.
        DeviceConnectionError
            If the connection is refused or the host cannot be reached or resolved.
        """
        if self._sock is not None:
            return self
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except TimeoutError:
            raise DeviceTimeoutError(
                f"no KST server answered at {self.host}:{self.port} within {self.timeout} s "
                "(is MatlabToolboxServer running on the pad? firewall?)"
            ) from None
        except OSError as exc:
            raise DeviceConnectionError(f"cannot connect to the KST server at {self.host}:{self.port}: {exc}") from None
        if self.nodelay:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self._splitter.clear()
        self._lines.clear()
        self._desynced = False
        self._owed = 0
        self.mode, self._motion = "idle", None
        self._t0 = time.monotonic()
        return self

    def close(self) -> None:
        """Send ``end`` (the server stops its session; no reply) and close the socket."""
        if self._sock is None:
            return
        with contextlib.suppress(OSError):  # a broken connection: close it anyway
            self._sock.sendall(codec.END)
        self.disconnect()

    def disconnect(self) -> None:
        """Close the socket without ``end`` (our simulated server then waits for the next client)."""
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.close()
        self._sock = None
        self.mode, self._motion = "idle", None

    def __enter__(self) -> Self:
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ line I/O
    def _require(self) -> socket.socket:
        if self._sock is None:
            raise ConnectionClosedError("not connected to a KST server (call connect())")
        return self._sock

    def _send(self, data: bytes) -> None:
        sock = self._require()
        self.requests += 1
        try:
            sock.sendall(data)
        except OSError as exc:
            self.disconnect()
            raise ConnectionClosedError(f"sending to the KST server failed: {exc}") from None

    def _fill(self, deadline: float | None) -> bool:
        """Receive once (until ``deadline``, None = just what is there); False if nothing came."""
        sock = self._require()
        wait = 0.0 if deadline is None else max(0.0, deadline - time.monotonic())
        ready, _, _ = select.select([sock], [], [], wait)
        if not ready:
            return False
        try:
            data = sock.recv(65536)
        except OSError as exc:
            self.disconnect()
            raise ConnectionClosedError(f"receiving from the KST server failed: {exc}") from None
        if not data:
            self.disconnect()
            raise ConnectionClosedError("the KST server closed the connection")
        for item in self._splitter.feed(data):
            if isinstance(item, FramingError):
                log.warning("KST reply dropped: %s", item)
            elif item.strip():  # empty lines (getPin's second line end) carry nothing
                self._lines.append(item.strip())
        return True

    def _next_line(self, deadline: float) -> str | None:
        """The next reply line, waiting until ``deadline`` (``time.monotonic()``); None if none came."""
        while not self._lines:
            if not self._fill(deadline) and time.monotonic() >= deadline:
                return None
        return self._lines.popleft()

    def _readline(self, timeout: float, what: str) -> str:
        line = self._next_line(time.monotonic() + timeout)
        if line is None:
            self._desynced = True
            self._owed += 1  # its reply may still come: resync() discards it
            self.timeouts += 1
            raise DeviceTimeoutError(f"no reply to {what} within {timeout:g} s (the next request resynchronises first)")
        return line

    def _completion(self, reply: str) -> bool:
        """Take ``reply`` as the end of the pending motion if it is one."""
        if self._motion is not None and reply in (codec.ACK, codec.INTERRUPTED, codec.NAK):
            self._motion_result, self._motion = reply, None
            return True
        return False

    def _exchange(self, data: bytes, what: str, timeout: float | None = None) -> str:
        if self._desynced:  # a request with its own (streaming) timeout resynchronises within it too
            self.resync(patience=timeout)
        self._send(data)
        while True:
            reply = self._readline(self.timeout if timeout is None else timeout, what)
            if not self._completion(reply):
                return reply

    def _ack(self, data: bytes, what: str, main_thread: bool = False) -> None:
        if self._motion is not None:
            raise KstStateError(
                f"{what}: a non-blocking motion is running; its end would be indistinguishable "
                "from this request's 'done' (wait_motion() or is_goal_reached() first)"
            )
        reply = self._exchange(data, what)
        self._check_word(reply, codec.ACK, what)
        if main_thread and self.ack_delay:
            time.sleep(self.ack_delay)

    @staticmethod
    def _check_word(reply: str, word: str, what: str) -> None:
        if reply == word:
            return
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        raise KstReplyError(f"{what}: expected {word!r}, got {reply[:80]!r}")

    def _values(self, data: bytes, n: int, what: str) -> np.ndarray:
        reply = self._exchange(data, what)
        if reply == codec.NAK:
            raise KstNakError(f"the KST server refused {what} (nak)", what)
        return codec.parse_values(reply, n)

    def resync(self, quiet: float = 0.05, patience: float | None = None) -> None:
        """Bring replies back in step after a timeout.

        Discards the replies still owed to requests that timed out (waiting for them at most
        ``max(timeout, 1 s)``: the real server may have dropped them), drains whatever else arrives
        until the line is ``quiet`` s silent, then probes with ``getJointsPositions`` (always answered)
        and drains once more. ``patience`` [s], when given, bounds both waits instead (a streamed
        command resynchronises within its own ``stream_timeout``: a control loop must not wait
        seconds to learn that the robot still does not answer).

        Raises
        ------
        DeviceTimeoutError
            If the server does not answer the probe (it is deaf: restart the app on the pad).
        """
        self.resyncs += 1
        self._desynced = False
        probe_timeout = self.timeout if patience is None else float(patience)
        end = time.monotonic() + (max(self.timeout, 1.0) if patience is None else float(patience))

        def take() -> bool:
            if not self._lines:
                return False
            reply = self._lines.popleft()
            if not self._completion(reply) and self._owed:
                self._owed -= 1
            return True

        while self._owed and time.monotonic() < end:  # the late replies of the requests that timed out
            if not take():
                self._fill(end)
        self._owed = 0

        def drain() -> None:
            while time.monotonic() < end:
                while take():
                    pass
                if not self._fill(time.monotonic() + quiet):
                    return

        drain()
        self._send(codec.GET_JOINTS)
        while True:
            try:
                reply = self._readline(max(0.0, end - time.monotonic()) + probe_timeout, "the resynchronisation probe")
            except DeviceTimeoutError:
                self._owed = 0
                raise DeviceTimeoutError(
                    "resynchronisation failed: the KST server does not answer "
                    "getJointsPositions (is it deaf? restart the app on the pad)"
                ) from None
            if self._completion(reply):
                continue
            try:
                codec.parse_values(reply, 7)
                break
            except KstReplyError:
                continue
        drain()
        log.info("KST replies resynchronised")

    def _main_thread(self, what: str) -> None:
        """Refuse requests the server's main thread would not answer now."""
        if self._motion is not None:
            raise KstStateError(
                f"{what}: the server answers it only after the running motion ends "
                "(use joint_positions() or streaming feedback)"
            )
        if self.mode != "idle":
            raise KstStateError(
                f"{what}: the server answers it only after {self.mode} stops "
                "(use the send_* feedback variants or joint_positions())"
            )


__all__ = ["KstTransport", "PendingMotion"]
