"""A simulated TiM5xx on TCP: :class:`TimServer` serves :class:`~.device.TimDevice` to many clients.

Two threads, neither of which ever blocks on a client:

* the **I/O thread** runs a ``selectors`` loop over the listening socket and every connection
  (non-blocking sockets). It splits incoming bytes into frames, answers each request in the
  dialect it came in, and queues ``sSN LMDscandata`` telegrams for subscribed connections. Each
  connection has its own output buffer; a client that does not read lets its buffer grow only up
  to ``max_backlog`` bytes, after which its stream telegrams are dropped (and counted) instead of
  queued, so one slow client never stalls the others.
* the **measurement thread** is the device's clock: every ``1 / scan_rate_hz`` seconds it calls
  ``scan_source()`` (while measuring), hands the scan to the device and wakes the I/O thread.

The server knows nothing about where scans come from: ``scan_source`` is any callable returning a
:class:`~.device.SourceScan` (or ``(ranges_m[, rssi[, index]])``). A source with a clock of its
own (a simulated world that casts its scans on its own schedule) passes ``scan_source=None``
instead and hands each scan over with :meth:`TimServer.push` the moment it is measured: there is
no measurement thread then, and no second clock that would add up to a scan period of delay. Bad input from a client is
logged (logger ``safecobot.interfaces.sick.server``) and answered with ``sFA`` where it could be
delimited; a connection that sends nothing but garbage is closed. A scan source that raises is
logged and reported by the device as an error state (``SCdevicestate`` 2).
"""

from __future__ import annotations

import contextlib
import logging
import queue
import selectors
import socket
import threading

from ...errors import ConfigurationError, InputTypeError, ProtocolError, SafecobotError
from .._lifecycle import ServerLifecycle, bind_listener, check_port
from . import sopas
from .codec import writer_for
from .device import Session, TimDevice, TimIdentity
from .framing import Dialect, Frame, FrameSplitter, encode_frame
from .sopas import build_payload, parse_message

log = logging.getLogger(__name__)

#: Largest request frame accepted from a client [bytes]; the longest real request is ~40 bytes.
DEFAULT_MAX_REQUEST = 4096
#: Consecutive framing/protocol errors after which a connection is closed.
MAX_CONSECUTIVE_ERRORS = 32


class _Connection:
    """One client: socket, splitter, output buffer and SOPAS session."""

    def __init__(self, sock: socket.socket, peer, max_request: int) -> None:
        self.sock = sock
        self.peer = f"{peer[0]}:{peer[1]}" if isinstance(peer, tuple) else str(peer)
        self.splitter = FrameSplitter(max_request)
        self.session = Session()
        self.out = bytearray()
        self.errors_in_a_row = 0
        self.dropped = 0


class TimServer(ServerLifecycle):
    """Simulated SICK TiM5xx on TCP (CoLa A and CoLa B on one port).

    Parameters
    ----------
    scan_source : callable or None
        ``scan_source() -> SourceScan | (ranges_m[, rssi[, index]])``: ranges (n_beams,) [m]
        over -135 ... +135 deg (ROS angles), 0 = no echo; called from the measurement thread at
        the scan rate. A repeated ``index`` means "no new scan" and is skipped. None: the scans
        are pushed (:meth:`push`); ``scan_rate_hz`` is then only what the telegrams report.
    host : str
        Address to listen on (default loopback).
    port : int
        TCP port (2112 on the device; 0 binds any free one: read it from :attr:`port` after
        :meth:`start`).
    n_beams : {811, 271}
        TiM561/571 or TiM551 beam grid.
    scan_rate_hz : float
        Scan frequency [Hz] (15 on the device; tests use more to run fast).
    identity : TimIdentity
        Type, firmware, serial number and counters the device reports.
    max_request : int
        Largest request frame [bytes]; longer ones are answered ``sFA 7`` and skipped.
    max_backlog : int
        Bytes a connection may have waiting to be sent before its stream telegrams are dropped.
    max_clients : int
        Connections served at once; more are accepted and closed at once (logged).
    send_buffer : int, optional
        Kernel send buffer per connection [bytes] (``SO_SNDBUF``); None keeps the system default.
        Small values make a stalled client hit ``max_backlog`` sooner.

    Raises
    ------
    ConfigurationError
        A port outside 0..65535, a backlog or client limit that is too small, or a bad device
        setting (beams, scan rate, serial number).

    Examples
    --------
    >>> with TimServer(lambda: np.full(811, 2.0), port=0) as server:   # doctest: +SKIP
    ...     host, port = server.address
    """

    def __init__(
        self,
        scan_source,
        host: str = "127.0.0.1",
        port: int = 2112,
        *,
        n_beams: int = 811,
        scan_rate_hz: float = 15.0,
        identity: TimIdentity = TimIdentity(),
        max_request: int = DEFAULT_MAX_REQUEST,
        max_backlog: int = 1 << 20,
        max_clients: int = 16,
        send_buffer: int | None = None,
    ) -> None:
        if scan_source is not None and not callable(scan_source):
            raise InputTypeError(
                f"scan_source must be callable or None (pushed scans), got {type(scan_source).__name__}"
            )
        port = check_port(port)
        if not isinstance(host, str):
            raise ConfigurationError(f"host must be an address or host name (str), got {host!r}")
        limits = (("max_backlog", max_backlog, 1024), ("max_clients", max_clients, 1), ("max_request", max_request, 16))
        for name, v, least in limits:
            if isinstance(v, bool) or not isinstance(v, int) or v < least:
                raise ConfigurationError(f"{name} must be an int >= {least}, got {v!r}")
        if send_buffer is not None and (
            isinstance(send_buffer, bool) or not isinstance(send_buffer, int) or send_buffer < 1
        ):
            raise ConfigurationError(f"send_buffer must be None or an int >= 1 [bytes], got {send_buffer!r}")
        self.device = TimDevice(n_beams, scan_rate_hz, identity)
        self.scan_source = scan_source
        self._bind = (host, port)
        self.max_request = int(max_request)
        self.max_backlog = int(max_backlog)
        self.max_clients = int(max_clients)
        self.send_buffer = send_buffer
        self._listener: socket.socket | None = None
        self._sel: selectors.BaseSelector | None = None
        self._wake_r: socket.socket | None = None
        self._wake_w: socket.socket | None = None
        self._conns: dict[socket.socket, _Connection] = {}
        self._scans: queue.SimpleQueue = queue.SimpleQueue()
        self._stop = threading.Event()
        self._first_scan = threading.Event()
        self._threads: list[threading.Thread] = []
        self._reboot = False
        self.dropped_telegrams = 0
        self.missed_scans = 0
        self._source_errors = 0

    # ------------------------------------------------------------------ lifecycle
    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the server listens on (the real port when constructed with port 0)."""
        if self._listener is None:
            return self._bind
        return self._listener.getsockname()[:2]

    @property
    def port(self) -> int:
        """TCP port the server listens on (the bound one when constructed with port 0 and started)."""
        return self.address[1]

    @property
    def running(self) -> bool:
        return bool(self._threads) and not self._stop.is_set()

    @property
    def client_count(self) -> int:
        return len(self._conns)

    def start(self, first_scan_timeout: float = 2.0) -> TimServer:
        """Bind, start the I/O and measurement threads, and wait for the first scan (returns self).

        Raises
        ------
        ConfigurationError
            If the address cannot be bound: the port is in use (choose another, or 0 for any free
            one), or the host is not an address of this machine.
        """
        if self._threads:
            return self
        listener = bind_listener(self._bind, 16)
        listener.setblocking(False)
        self._listener = listener
        wake_r, wake_w = socket.socketpair()
        wake_r.setblocking(False)
        wake_w.setblocking(False)
        self._wake_r, self._wake_w = wake_r, wake_w
        sel = selectors.DefaultSelector()
        sel.register(listener, selectors.EVENT_READ, "listener")
        sel.register(wake_r, selectors.EVENT_READ, "wake")
        self._sel = sel
        self._stop.clear()
        self._threads = [threading.Thread(target=self._io_loop, name="tim-io", daemon=True)]
        if self.scan_source is not None:
            self._threads.append(threading.Thread(target=self._measure_loop, name="tim-measure", daemon=True))
        for t in self._threads:
            t.start()
        if self.scan_source is not None and not self._first_scan.wait(first_scan_timeout):
            log.warning(
                "no scan from the scan source within %.1f s of start; polls are refused until one comes",
                first_scan_timeout,
            )
        log.info("TiM5xx simulator listening on %s:%d", *self.address)
        return self

    def stop(self, timeout: float = 2.0) -> None:
        """Stop both threads and close every socket (idempotent)."""
        if not self._threads:
            return
        self._stop.set()
        self._wake()
        for t in self._threads:
            if t is not threading.current_thread():
                t.join(timeout)
        self._threads = []
        for conn in list(self._conns.values()):
            self._close(conn, "server stopping")
        for s in (self._listener, self._wake_r, self._wake_w):
            if s is not None:
                s.close()
        if self._sel is not None:
            self._sel.close()
        self._listener = self._wake_r = self._wake_w = self._sel = None

    # ------------------------------------------------------------------ measurement thread
    def _measure_loop(self) -> None:
        # A fixed schedule on the device's clock, like the mirror's revolutions: each scan is stamped with its
        # slot, so a late thread neither shifts the stamps nor bunches them.
        clock = self.device.clock
        period = 1.0 / self.device.scan_rate_hz
        due = clock()
        while not self._stop.is_set():
            if self.device.measuring:
                self._measure_once(due)
            due += period
            late = clock() - due
            if late > period:  # fell behind (slow source): skip whole revolutions, do not bunch scans
                skipped = int(late // period)
                self.missed_scans += skipped
                due += skipped * period
            self._stop.wait(max(0.0, due - clock()))

    def push(self, scan, measured_at: float | None = None) -> bool:
        """Hand one measured scan to the device and stream it (a server built with ``scan_source=None``).

        Parameters
        ----------
        scan : SourceScan, or tuple ``(ranges_m[, rssi[, index]])``, or array of ranges
            As a scan source returns it; a repeated ``index`` is skipped.
        measured_at : float, optional
            When it was measured, on the device's clock (:attr:`TimDevice.clock`) [s]; default now.

        Returns
        -------
        bool
            True when the device took it; False while it is not measuring (``LMCstopmeas``) or
            when the index repeats the last one.

        Raises
        ------
        InputShapeError, NonFiniteError, InputTypeError, ScanValueError
            A scan the device cannot hold (see :meth:`TimDevice.accept_scan`); the device is not changed.
        """
        if not self.device.measuring:
            return False
        m = self.device.accept_scan(scan, measured_at=measured_at)
        if m is None:
            return False
        self._first_scan.set()
        self._scans.put(m)
        self._wake()
        return True

    def _measure_once(self, due: float) -> None:
        source = self.scan_source
        if source is None:  # pushed scans: no measurement thread runs this
            return
        try:
            raw = source()
            scan = self.device.accept_scan(raw, measured_at=due)
        except Exception as exc:  # a faulty source must not kill the device
            self._source_errors += 1
            if self._source_errors in (1, 10) or self._source_errors % 1000 == 0:  # not 15 tracebacks a second
                if isinstance(exc, SafecobotError):
                    log.error("scan source returned an unusable scan (%d in a row): %s", self._source_errors, exc)
                else:
                    log.exception("scan source raised (%d in a row)", self._source_errors)
            self.device.mark_source_failed()
            return
        if self._source_errors:
            log.info("scan source recovered after %d failed scans", self._source_errors)
            self._source_errors = 0
        if scan is not None:
            self._first_scan.set()
            self._scans.put(scan)
            self._wake()

    def _wake(self) -> None:
        try:
            if self._wake_w is not None:
                self._wake_w.send(b"\0")
        except (BlockingIOError, OSError):
            pass  # already awake (buffer full) or shutting down

    # ------------------------------------------------------------------ I/O thread
    def _io_loop(self) -> None:
        sel = self._sel
        if sel is None:
            return
        while not self._stop.is_set():
            try:
                events = sel.select(timeout=0.5)
            except (OSError, ValueError):
                break
            for key, mask in events:
                if key.data == "listener":
                    self._accept()
                elif key.data == "wake":
                    self._drain_wake()
                else:
                    conn = key.data
                    try:
                        if mask & selectors.EVENT_READ:
                            self._read(conn)
                        if mask & selectors.EVENT_WRITE and conn.sock in self._conns:
                            self._flush(conn)
                    except Exception:  # a bug triggered by one client must not stop the others
                        log.exception("internal error serving %s", conn.peer)
                        self._close(conn, "internal error")
            try:
                self._publish_scans()
            except Exception:
                log.exception("internal error while streaming a scan")
            if self._reboot:
                self._do_reboot()

    def _accept(self) -> None:
        if self._listener is None or self._sel is None:
            return
        try:
            sock, peer = self._listener.accept()
        except (BlockingIOError, OSError):
            return
        if len(self._conns) >= self.max_clients:
            log.warning("refusing %s: already %d clients", peer, len(self._conns))
            sock.close()
            return
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if self.send_buffer:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, int(self.send_buffer))
        conn = _Connection(sock, peer, self.max_request)
        self._conns[sock] = conn
        self._sel.register(sock, selectors.EVENT_READ, conn)
        log.info("client %s connected (%d now)", conn.peer, len(self._conns))

    def _drain_wake(self) -> None:
        if self._wake_r is None:
            return
        try:
            while self._wake_r.recv(4096):
                pass
        except (BlockingIOError, OSError):
            pass

    def _read(self, conn: _Connection) -> None:
        try:
            data = conn.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._close(conn, f"receive failed: {exc}")
            return
        if not data:
            self._close(conn, "closed by the client")
            return
        for item in conn.splitter.feed(data):
            if isinstance(item, Frame):
                self._request(conn, item)
            else:
                self._bad_input(conn, item)
            if conn.sock not in self._conns:
                return
        if conn.errors_in_a_row > MAX_CONSECUTIVE_ERRORS:
            self._close(conn, f"more than {MAX_CONSECUTIVE_ERRORS} malformed frames in a row")

    def _bad_input(self, conn: _Connection, err) -> None:
        conn.errors_in_a_row += 1
        log.warning("client %s: %s", conn.peer, err)
        if getattr(err, "reason", "") == "oversized":  # delimitable: answer it like the device's buffer overflow
            dialect = Dialect.COLA_B if err.dialect == "B" else Dialect.COLA_A
            self._send_error(conn, sopas.BUFFER_OVERFLOW, dialect)

    def _request(self, conn: _Connection, frame: Frame) -> None:
        try:
            msg = parse_message(frame)
        except ProtocolError as exc:
            conn.errors_in_a_row += 1
            log.warning("client %s sent a frame that is not a SOPAS request: %s", conn.peer, exc)
            printable = all(0x20 <= b <= 0x7E for b in frame.payload)
            code = (
                sopas.COLA_A_INVALID_CHARACTER
                if frame.dialect is Dialect.COLA_A and not printable
                else sopas.UNKNOWN_COLA_COMMAND
            )
            self._send_error(conn, code, frame.dialect)
            return
        conn.errors_in_a_row = 0
        try:
            reply = self.device.handle(msg, conn.session)
        except Exception:  # answer as a device with an internal fault would, and go on
            log.exception("client %s: internal error answering %s", conn.peer, msg)
            self._send_error(conn, sopas.INTERNAL, msg.dialect)
            return
        log.debug("client %s: %s -> %d replies", conn.peer, msg, len(reply.payloads))
        for payload in reply.payloads:
            self._queue(conn, encode_frame(payload, msg.dialect))
        if reply.note:
            log.info("client %s: refused %s: %s", conn.peer, msg, reply.note)
        if reply.reboot:
            self._reboot = True

    def _send_error(self, conn: _Connection, code: int, dialect: Dialect) -> None:
        payload = build_payload("sFA", "", writer_for(dialect).uint(code, 16).payload(), dialect)
        self._queue(conn, encode_frame(payload, dialect))

    def _queue(self, conn: _Connection, data: bytes) -> None:
        if len(conn.out) > 4 * self.max_backlog:  # it neither reads nor stops asking: give up on it
            self._close(conn, "output backlog too large (the client does not read its replies)")
            return
        first = not conn.out
        conn.out += data
        if first:
            self._flush(conn)

    def _flush(self, conn: _Connection) -> None:
        try:
            sent = conn.sock.send(conn.out)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError as exc:
            self._close(conn, f"send failed: {exc}")
            return
        del conn.out[:sent]
        events = selectors.EVENT_READ | (selectors.EVENT_WRITE if conn.out else 0)
        if self._sel is None:
            return
        try:
            self._sel.modify(conn.sock, events, conn)
        except (KeyError, ValueError, OSError):
            return

    def _publish_scans(self) -> None:
        while True:
            try:
                scan = self._scans.get_nowait()
            except queue.Empty:
                return
            for conn in list(self._conns.values()):
                s = conn.session
                if not s.streaming or not self.device.stream_due(s):
                    continue
                if len(conn.out) > self.max_backlog:  # slow reader: drop this telegram for it only
                    conn.dropped += 1
                    self.dropped_telegrams += 1
                    if conn.dropped in (1, 10, 100) or conn.dropped % 1000 == 0:
                        log.warning("client %s does not keep up: %d stream telegrams dropped", conn.peer, conn.dropped)
                    continue
                payload = self.device.scan_telegram(s, scan, s.stream_dialect, "sSN")
                self._queue(conn, encode_frame(payload, s.stream_dialect))

    def _do_reboot(self) -> None:
        self._reboot = False
        for conn in list(self._conns.values()):
            try:  # the sAN mSCreboot reply first, then the device goes away as a real one does
                conn.sock.setblocking(True)
                conn.sock.settimeout(0.5)
                conn.sock.sendall(conn.out)
            except OSError:
                pass
            conn.out.clear()
            self._close(conn, "device reboot")
        while not self._scans.empty():
            self._scans.get_nowait()
        self.device.reboot()
        log.info("simulated reboot done")

    def _close(self, conn: _Connection, why: str) -> None:
        if self._conns.pop(conn.sock, None) is None:
            return
        try:
            if self._sel is not None:
                self._sel.unregister(conn.sock)
        except (KeyError, ValueError, AttributeError):
            pass
        with contextlib.suppress(OSError):
            conn.sock.close()
        log.info("client %s disconnected: %s", conn.peer, why)


__all__ = ["TimServer", "DEFAULT_MAX_REQUEST"]
