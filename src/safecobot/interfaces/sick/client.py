"""TCP client for SICK TiM5xx scanners (and :class:`~.server.TimServer`), CoLa A or CoLa B.

Every socket operation has a timeout; every refusal (``sFA``) becomes a
:class:`~safecobot.errors.SopasError` carrying the SOPAS error name; a stream that stalls raises
:class:`~safecobot.errors.StaleScanError`.

>>> with TimClient("192.168.0.1") as tim:           # doctest: +SKIP
...     tim.login()
...     print(tim.device_info())
...     scan = tim.poll()                            # one scan, sRN LMDscandata
...     tim.start_stream()                           # sEN LMDscandata 1
...     for scan in tim.scans(count=15):
...         print(scan.scan_counter, scan.ranges_m.max())
...     tim.stop_stream()

Replies are matched to requests by type and name, so ``sSN`` scan telegrams that arrive while
waiting for a reply are kept for :meth:`TimClient.read_scan`. Devices answer in the dialect they
are set to; the client reads either.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import socket
import time
from dataclasses import dataclass

from ...errors import (
    ConfigurationError,
    ConnectionClosedError,
    DeviceConnectionError,
    DeviceError,
    DeviceTimeoutError,
    InputTypeError,
    InputValueError,
    ProtocolError,
    SopasError,
    StaleScanError,
)
from .._lifecycle import check_port
from . import sopas
from .codec import writer_for
from .device import PASSWORDS
from .framing import DEFAULT_MAX_FRAME, Dialect, Frame, FrameSplitter, encode_frame
from .parser import decode_scan_message
from .scan import TimScan
from .scancfg import ScanDataConfig
from .sopas import Message, build_payload, parse_message, read_sopas_error, sopas_error_name

log = logging.getLogger(__name__)

#: Factory address and port of a TiM5xx (SICK's operating instructions; sick_scan_xd's launch files).
DEFAULT_HOST = "192.168.0.1"
DEFAULT_PORT = 2112


@dataclass(frozen=True)
class DeviceInfo:
    """What a TiM tells about itself.

    Attributes
    ----------
    device_type, ident_version : str
        DeviceIdent (type name and version string).
    serial_number, firmware_version : str
    device_state : int
        SCdevicestate: 0 busy, 1 ready, 2 error.
    """

    device_type: str
    ident_version: str
    serial_number: str
    firmware_version: str
    device_state: int


class TimClient:
    """Connection to one TiM5xx.

    Parameters
    ----------
    host : str
        Device address (factory default 192.168.0.1).
    port : int
        TCP port (2112).
    dialect : Dialect
        Dialect the requests are sent in (replies in either are understood).
    timeout : float
        Default time to wait for a reply or a scan [s].
    connect_timeout : float
        Time to wait for the TCP connection [s].
    max_frame : int
        Largest frame accepted from the device [bytes].

    Raises
    ------
    ConfigurationError
        A host that is not a str, a port outside 1..65535, or a timeout that is not a finite
        number > 0 s.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        *,
        dialect: Dialect = Dialect.COLA_A,
        timeout: float = 2.0,
        connect_timeout: float = 3.0,
        max_frame: int = DEFAULT_MAX_FRAME,
    ) -> None:
        if not isinstance(dialect, Dialect):
            raise ConfigurationError(f"dialect must be a Dialect (Dialect.COLA_A or COLA_B), got {dialect!r}")
        if not isinstance(host, str) or not host:
            raise ConfigurationError(f"host must be an address or host name (str), got {host!r}")
        if check_port(port) == 0:
            raise ConfigurationError("port 0 means 'any free port' to a server; a client needs the device's port")
        for name, v in (("timeout", timeout), ("connect_timeout", connect_timeout)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and 0 < v < float("inf")):
                raise ConfigurationError(f"{name} must be a finite number > 0 s, got {v!r}")
        self.host, self.port = host, int(port)
        self.dialect = dialect
        self.timeout = float(timeout)
        self.connect_timeout = float(connect_timeout)
        self._splitter = FrameSplitter(max_frame)
        self._sock: socket.socket | None = None
        self._pending: collections.deque[Message] = collections.deque()  # replies/events read but not used yet
        self._scans: collections.deque[Message] = collections.deque()  # sSN LMDscandata, oldest first
        self.streaming = False

    # ------------------------------------------------------------------ connection
    def connect(self) -> TimClient:
        """Open the TCP connection (returns self).

        Raises
        ------
        DeviceTimeoutError
            If the device does not accept within ``connect_timeout``.
        DeviceConnectionError
            If the connection is refused, the host is unreachable or cannot be resolved.
        """
        if self._sock is not None:
            return self
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout)
        except TimeoutError:
            raise DeviceTimeoutError(
                f"no TCP connection to {self.host}:{self.port} within {self.connect_timeout:g} s"
            ) from None
        except OSError as exc:
            raise DeviceConnectionError(f"cannot connect to {self.host}:{self.port}: {exc}") from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        self._splitter.clear()
        self._pending.clear()
        self._scans.clear()
        return self

    def close(self) -> None:
        """Close the connection (stops a stream first, best effort)."""
        if self._sock is None:
            return
        if self.streaming:
            with contextlib.suppress(DeviceError, DeviceTimeoutError, ConnectionError, ProtocolError):
                self.stop_stream(timeout=min(self.timeout, 0.5))
        try:
            self._sock.close()
        finally:
            self._sock = None
            self.streaming = False

    @property
    def connected(self) -> bool:
        return self._sock is not None

    def __enter__(self) -> TimClient:
        return self.connect()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ requests
    def request(self, kind: str, name: str, fill=None, timeout: float | None = None) -> Message:
        """Send one request and wait for its reply.

        Parameters
        ----------
        kind : {"sRN", "sWN", "sMN", "sEN", "sRI"}
        name : str
            Variable, method or event name (the index for ``sRI``).
        fill : callable, optional
            ``fill(writer)`` writes the parameters with a :mod:`.codec` writer.
        timeout : float, optional
            [s]; default ``self.timeout``.

        Returns
        -------
        Message
            The reply (``sRA``, ``sWA``, ``sAN``/``sMA`` or ``sEA``).

        Raises
        ------
        SopasError
            The device answered ``sFA`` (``err.name`` is the SOPAS error name).
        DeviceTimeoutError, ConnectionClosedError
        """
        if kind not in sopas.REPLY_KINDS:
            raise InputTypeError(f"kind must be one of {', '.join(sopas.REPLY_KINDS)}, got {kind!r}")
        w = writer_for(self.dialect)
        if fill is not None:
            fill(w)
        if kind == "sRI":  # read by index: "sRI <hex>" (CoLa A), "sRI" + uint16 (CoLa B)
            index = int(name)
            payload = (b"sRI %X" % index) if self.dialect is Dialect.COLA_A else b"sRI" + index.to_bytes(2, "big")
        else:
            payload = build_payload(kind, name, w.payload(), self.dialect)
        self._send(encode_frame(payload, self.dialect))
        wanted = sopas.REPLY_KINDS[kind]
        text = f"{kind} {name}"
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            msg = self._next_message(deadline, f"reply to '{text}'")
            if msg.kind == "sFA":
                code = _sopas_code(msg)
                err = sopas_error_name(code)
                raise SopasError(f"{self.host}:{self.port} refused '{text}': sFA {code} ({err})", code, err, text)
            if msg.kind in wanted and msg.name == name:
                return msg
            log.debug("ignoring %s while waiting for a reply to %s", msg, text)

    def _send(self, data: bytes) -> None:
        sock = self._require()
        try:
            sock.settimeout(self.timeout)
            sock.sendall(data)
        except TimeoutError:
            raise DeviceTimeoutError(f"sending to {self.host}:{self.port} took more than {self.timeout:g} s") from None
        except OSError as exc:
            self._drop()
            raise ConnectionClosedError(f"connection to {self.host}:{self.port} broke while sending: {exc}") from None

    def _require(self) -> socket.socket:
        if self._sock is None:
            raise DeviceConnectionError(
                f"not connected to {self.host}:{self.port}; call connect() or use 'with TimClient(...)'"
            )
        return self._sock

    def _drop(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None
        self.streaming = False

    def _next_message(self, deadline: float, what: str) -> Message:
        """The next non-scan message; scan telegrams met on the way are queued."""
        while not self._pending:
            self._receive(deadline, what)
        return self._pending.popleft()

    def _receive(self, deadline: float, what: str) -> None:
        """Read once from the socket (until ``deadline``) and sort the frames it completes."""
        sock = self._require()
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise DeviceTimeoutError(f"{self.host}:{self.port}: no {what} within the timeout")
        sock.settimeout(remaining)
        try:
            data = sock.recv(65536)
        except TimeoutError:
            raise DeviceTimeoutError(f"{self.host}:{self.port}: no {what} within the timeout") from None
        except OSError as exc:
            self._drop()
            raise ConnectionClosedError(f"connection to {self.host}:{self.port} broke: {exc}") from None
        if not data:
            self._drop()
            raise ConnectionClosedError(f"{self.host}:{self.port} closed the connection while waiting for {what}")
        for item in self._splitter.feed(data):
            if not isinstance(item, Frame):
                log.warning("%s:%d sent a malformed frame: %s", self.host, self.port, item)
                continue
            try:
                msg = parse_message(item)
            except ProtocolError as exc:
                log.warning("%s:%d sent a frame that is not SOPAS: %s", self.host, self.port, exc)
                continue
            if msg.kind == "sSN" and msg.name == "LMDscandata":
                self._scans.append(msg)
            else:
                self._pending.append(msg)

    # ------------------------------------------------------------------ login and info
    def login(self, level: int = 3, password: int | None = None) -> None:
        """``sMN SetAccessMode``: level 3 "authorized client" (F4724744) or 4 "service" (81BE23AA).

        Raises
        ------
        DeviceError
            If the device refused the password (``sAN SetAccessMode 0``).
        """
        if password is None:
            if level not in PASSWORDS:
                raise InputValueError(
                    f"no default password for access level {level}; known levels: {sorted(PASSWORDS)}"
                )
            password = PASSWORDS[level]
        reply = self.request("sMN", "SetAccessMode", lambda w: w.uint(level, 8).uint(password, 32))
        if reply.reader().uint(8, "result") != 1:
            raise DeviceError(f"{self.host}:{self.port} refused access level {level} (wrong password)")

    def set_dialect(self, dialect: Dialect) -> None:
        """``sWN EIHstCola 0/1`` (needs :meth:`login`), then send in ``dialect``.

        A real device may only switch after ``mEEwriteall`` and a reconnect (sick_scan_xd warns it can
        take up to 30 s); the simulator answers both dialects at once.
        """
        self.request("sWN", "EIHstCola", lambda w: w.uint(1 if dialect is Dialect.COLA_B else 0, 8))
        self.dialect = dialect

    def device_ident(self) -> tuple[str, str]:
        """(type, version) from ``sRN DeviceIdent``."""
        r = self.request("sRN", "DeviceIdent").reader()
        return r.string("device type"), r.string("version")

    def _read_string(self, name: str) -> str:
        return self.request("sRN", name).reader().string(name)

    def serial_number(self) -> str:
        return self._read_string("SerialNumber")

    def firmware_version(self) -> str:
        return self._read_string("FirmwareVersion")

    def location_name(self) -> str:
        return self._read_string("LocationName")

    def device_state(self) -> int:
        """``SCdevicestate``: 0 busy, 1 ready, 2 error."""
        return self.request("sRN", "SCdevicestate").reader().uint(8, "device state")

    def device_info(self) -> DeviceInfo:
        """DeviceIdent, SerialNumber, FirmwareVersion and SCdevicestate in one go."""
        dtype, version = self.device_ident()
        return DeviceInfo(dtype, version, self.serial_number(), self.firmware_version(), self.device_state())

    # ------------------------------------------------------------------ configuration
    def output_range(self) -> tuple[int, int, int]:
        """``LMPoutputRange``: (step, start, stop) in 1/10000 deg, SICK angles (start -450000 = -45 deg)."""
        r = self.request("sRN", "LMPoutputRange").reader()
        sectors = r.uint(16, "number of sectors")
        if sectors < 1:
            raise ProtocolError("LMPoutputRange reply has no sector")
        return r.uint(32, "angular step"), r.int(32, "start angle"), r.int(32, "stop angle")

    def set_output_range(self, step: int, start: int, stop: int) -> None:
        """``sWN LMPoutputRange 1 step start stop`` (1/10000 deg, SICK angles; needs :meth:`login`)."""
        self.request("sWN", "LMPoutputRange", lambda w: w.uint(1, 16).uint(step, 32).int(start, 32).int(stop, 32))

    def scan_config(self) -> ScanDataConfig:
        """``sRN LMDscandatacfg``."""
        return ScanDataConfig.read(self.request("sRN", "LMDscandatacfg").reader())

    def set_scan_config(self, cfg: ScanDataConfig) -> None:
        """``sWN LMDscandatacfg ...`` (RSSI, its resolution, device name, time block, output rate)."""
        self.request("sWN", "LMDscandatacfg", cfg.write)

    def start_measurement(self) -> None:
        """``sMN LMCstartmeas`` (laser and motor on; needs :meth:`login`)."""
        self._method_result("LMCstartmeas", 0)

    def stop_measurement(self) -> None:
        """``sMN LMCstopmeas`` (needs :meth:`login`)."""
        self._method_result("LMCstopmeas", 0)

    def run(self) -> None:
        """``sMN Run``: leave configuration mode (logs out)."""
        self._method_result("Run", 1)

    def save_parameters(self) -> None:
        """``sMN mEEwriteall``: keep the configuration over a power cycle (needs :meth:`login`)."""
        self._method_result("mEEwriteall", 1)

    def reboot(self) -> None:
        """``sMN mSCreboot`` (needs :meth:`login`); the device then closes the connection."""
        self.request("sMN", "mSCreboot")
        self._drop()

    def _method_result(self, name: str, ok: int) -> None:
        result = self.request("sMN", name).reader().uint(8, "result")
        if result != ok:
            raise DeviceError(f"{self.host}:{self.port}: sMN {name} returned {result}, expected {ok}")

    # ------------------------------------------------------------------ scans
    def poll(self, timeout: float | None = None) -> TimScan:
        """One scan now: ``sRN LMDscandata`` (the device's latest scan)."""
        return decode_scan_message(self.request("sRN", "LMDscandata", timeout=timeout))

    def start_stream(self) -> None:
        """``sEN LMDscandata 1``: the device sends every scan (``sSN``) until :meth:`stop_stream`."""
        reply = self.request("sEN", "LMDscandata", lambda w: w.uint(1, 8))
        if reply.reader().uint(8, "subscription") != 1:
            raise DeviceError(f"{self.host}:{self.port} did not confirm the LMDscandata subscription")
        self.streaming = True

    def stop_stream(self, timeout: float | None = None) -> None:
        """``sEN LMDscandata 0``; scans still queued are discarded."""
        self.request("sEN", "LMDscandata", lambda w: w.uint(0, 8), timeout=timeout)
        self.streaming = False
        self._scans.clear()

    def read_scan(self, timeout: float | None = None) -> TimScan:
        """The next streamed scan (oldest first).

        Raises
        ------
        StaleScanError
            If no scan arrives within ``timeout`` [s] (default ``self.timeout``): the stream stalled
            or was never started.
        TelegramError
            If the telegram is malformed.
        """
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while not self._scans:
            try:
                self._receive(deadline, "scan telegram")
            except DeviceTimeoutError:
                hint = "" if self.streaming else " (no stream started: call start_stream())"
                raise StaleScanError(
                    f"{self.host}:{self.port}: no scan within {self.timeout if timeout is None else timeout:g} s{hint}"
                ) from None
        return decode_scan_message(self._scans.popleft())

    def scans(self, count: int | None = None, timeout: float | None = None):
        """Iterate over streamed scans (``count`` of them, or until an error)."""
        n = 0
        while count is None or n < count:
            yield self.read_scan(timeout)
            n += 1

    def __iter__(self):
        return self.scans()


def _sopas_code(msg: Message) -> int:
    try:
        return read_sopas_error(msg)
    except ProtocolError:
        return -1


__all__ = ["TimClient", "DeviceInfo", "DEFAULT_HOST", "DEFAULT_PORT"]
