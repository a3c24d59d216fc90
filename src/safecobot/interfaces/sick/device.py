"""The simulated TiM5xx itself: its variables, methods, access levels and scan telegrams, no I/O.

:class:`TimDevice` answers one SOPAS request at a time (:meth:`TimDevice.handle`) and turns
measured scans into ``LMDscandata`` telegrams for a connection (:meth:`TimDevice.scan_telegram`);
:class:`~.server.TimServer` does the sockets and the timing. What it answers (docs/sick-tim.md, "What the
simulator answers"):

=====================  ===================================================  ==============
request                reply                                                needs level 3
=====================  ===================================================  ==============
sMN SetAccessMode l p  sAN SetAccessMode 1 (0 for a wrong password)         no
sMN Run                sAN Run 1 (and logs out)                             no
sMN LMCstartmeas/stop  sAN LMCstartmeas 0 / sAN LMCstopmeas 0               yes
sMN mEEwriteall        sAN mEEwriteall 1 (saves the configuration)          yes
sMN mSCreboot          sAN mSCreboot, then a restart (connections closed)   yes
sRN/sRI0/sRI 0         DeviceIdent, SerialNumber, FirmwareVersion,          no
                       SCdevicestate, ODoprh, ODpwrc, LocationName,
                       LMPoutputRange, LMDscandatacfg, EIHstCola,
                       LFPparticle, LFPmeanfilter, LMDscandata (one scan)
sWN ...                sWA ...: LMPoutputRange, LMDscandatacfg, EIHstCola,  yes
                       LocationName, LFPparticle, LFPmeanfilter
sEN LMDscandata 1/0    sEA LMDscandata 1/0, then sSN telegrams              no
anything else          sFA <code> (2 method, 3 variable, 15 event, 12 type)
=====================  ===================================================  ==============

Bad parameters are answered with ``sFA``: too few → 8 (BUFFER_UNDERFLOW), too many → 7
(BUFFER_OVERFLOW), not a number → 17 (COLA_A_INVALID_CHARACTER), does not fit → 16
(COLA_A_VALUE_OVERFLOW), a value the device does not allow → 4 (LOCALCONDITIONFAILED); a write
without level 3 → 10, a method without it → 1. **The choice of codes for bad parameters is
this simulator's (not checked against a device).**
"""

from __future__ import annotations

import copy
import datetime as _dt
import threading
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ...errors import (
    ConfigurationError,
    InputShapeError,
    InputTypeError,
    NonFiniteError,
    ScanValueError,
    SopasError,
    TelegramError,
)
from . import sopas
from .builder import TIM5XX_START, TIM5XX_STEPS, build_lmdscandata
from .codec import writer_for
from .framing import Dialect
from .scan import ScanTime
from .scancfg import ScanDataConfig
from .sopas import Message, build_payload

#: (level, password) pairs the device accepts: "authorized client" and "service" (the TiM5xx defaults).
PASSWORDS = {3: 0xF4724744, 4: 0x81BE23AA}
#: Last beam of a TiM5xx [1/10000 deg] = 225 deg.
TIM5XX_STOP = 2250000
#: Remission given to echoes when the scan source provides none (8-bit scale).
DEFAULT_REMISSION = 100
#: Longest LocationName accepted [characters] (guessed; the factory value is "not defined").
MAX_LOCATION_NAME = 16


@dataclass(frozen=True)
class SourceScan:
    """What a scan source hands the simulated device for one scan.

    Attributes
    ----------
    ranges_m : ndarray, shape (n_beams,)
        Ranges [m] over the full field of view (-135 ... +135 deg, ROS convention), 0 = no echo.
    rssi : ndarray, shape (n_beams,), optional
        Remission 0..255 (8-bit scale; scaled by 257 for a 16-bit channel).
    index : int, optional
        The source's scan number; a repeated index means "no new scan yet" and is skipped.
    """

    ranges_m: np.ndarray
    rssi: np.ndarray | None = None
    index: int | None = None


@dataclass(frozen=True)
class MeasuredScan:
    """A scan as the device holds it: validated source data plus device counters and clocks.

    Attributes
    ----------
    ranges_m : ndarray, shape (n_beams,)
        Ranges [m], full field of view, 0 = no echo (read-only).
    rssi : ndarray of int, shape (n_beams,), or None
        Remission 0..255 from the source.
    scan_counter : int
        Device scan counter (uint16, wraps).
    time_us : int
        Device time at the end of the scan [µs since power-on] (uint32).
    wall_time : datetime
        UTC time of the scan (for the optional time block).
    source_index : int or None
        The source's own scan number.
    """

    ranges_m: np.ndarray
    rssi: np.ndarray | None
    scan_counter: int
    time_us: int
    wall_time: _dt.datetime
    source_index: int | None


@dataclass(frozen=True)
class TimIdentity:
    """Fixed facts of the simulated device (the values are made up but shaped like a TiM5xx's).

    Attributes
    ----------
    device_type : str
        DeviceIdent name (``TiM561`` for 811 beams, ``TiM551`` for 271 by default).
    firmware : str
        FirmwareVersion (the real TiM5xx in the sick_scan_xd log says ``V2.60``).
    serial : str
        SerialNumber, 8 digits; the telegram's uint32 serial field is its decimal value.
    device_number : int
        Device number in telegrams.
    operating_hours, power_on_count : int
        ODoprh and ODpwrc (uint32; the log shows 0x68C and 0x79).
    """

    device_type: str = ""
    firmware: str = "V2.60"
    serial: str = "17250140"
    device_number: int = 1
    operating_hours: int = 0x68C
    power_on_count: int = 0x79


@dataclass
class DeviceConfig:
    """Everything a client can write (and ``mEEwriteall`` saves)."""

    scan: ScanDataConfig = field(default_factory=ScanDataConfig)
    output_range: tuple[int, int, int] = (3333, TIM5XX_START, TIM5XX_STOP)  # step, start, stop [1/10000 deg]
    location_name: str = "not defined"
    cola_dialect: int = 0  # EIHstCola: 0 = CoLa A, 1 = CoLa B (both are always accepted here)
    particle_filter: tuple[int, int] = (0, 500)  # LFPparticle: enable, threshold
    mean_filter: tuple[int, int, int] = (0, 2, 0)  # LFPmeanfilter: enable, scans, reserved


@dataclass
class Session:
    """Per-connection state: login, subscription, telegram counter."""

    access_level: int = 0
    streaming: bool = False
    stream_dialect: Dialect = Dialect.COLA_A
    telegram_counter: int = 0  # of LMDscandata telegrams sent on this connection (uint16, wraps)
    scans_seen: int = 0  # since the subscription, for the output rate

    def next_telegram_number(self) -> int:
        self.telegram_counter = (self.telegram_counter + 1) & 0xFFFF
        return self.telegram_counter


@dataclass(frozen=True)
class Reply:
    """What :meth:`TimDevice.handle` wants sent: payloads (in the request's dialect) and actions."""

    payloads: tuple[bytes, ...]
    reboot: bool = False
    note: str = ""  # why a request was refused (for the log; the wire carries only the code)


def _refused(code: int, why: str) -> SopasError:
    """The refusal of a request with ``sFA <code>`` (raised inside the device, answered by ``handle``)."""
    return SopasError(why, code, sopas.sopas_error_name(code))


class TimDevice:
    """State and command handling of a simulated TiM5xx (thread-safe; no sockets, no timing).

    Parameters
    ----------
    n_beams : {811, 271}
        TiM561/571 (0.3333 deg) or TiM551 (1 deg) over 270 deg.
    scan_rate_hz : float
        Scanning frequency written into telegrams [Hz] (15 on the real device).
    identity : TimIdentity
    clock : callable
        Monotonic time [s]; µs counters run from its value at construction (power-on).
    """

    def __init__(
        self,
        n_beams: int = 811,
        scan_rate_hz: float = 15.0,
        identity: TimIdentity = TimIdentity(),
        clock=time.monotonic,
    ) -> None:
        if isinstance(n_beams, bool) or n_beams not in TIM5XX_STEPS:
            raise ConfigurationError(
                f"n_beams must be one of {sorted(TIM5XX_STEPS)} (TiM551 / TiM561), got {n_beams!r}"
            )
        if isinstance(scan_rate_hz, bool) or not (
            isinstance(scan_rate_hz, (int, float)) and 0.0 < scan_rate_hz <= 1000.0
        ):
            raise ConfigurationError(f"scan_rate_hz must be in (0, 1000] Hz, got {scan_rate_hz!r}")
        if not isinstance(identity, TimIdentity):
            raise ConfigurationError(f"identity must be a TimIdentity, got {type(identity).__name__}")
        if not (identity.serial.isdigit() and len(identity.serial) <= 9):
            raise ConfigurationError(f"serial must be up to 9 digits (it is sent as a uint32), got {identity.serial!r}")
        self.n_beams = int(n_beams)
        self.step = TIM5XX_STEPS[self.n_beams]
        self.scan_rate_hz = float(scan_rate_hz)
        if not identity.device_type:
            identity = replace(identity, device_type="TiM561" if self.n_beams == 811 else "TiM551")
        self.identity = identity
        self._clock = clock
        self._lock = threading.RLock()
        self._saved = DeviceConfig(output_range=(self.step, TIM5XX_START, TIM5XX_STOP))
        self._power_on()

    def _power_on(self) -> None:
        self.config = copy.deepcopy(self._saved)
        self.measuring = True  # a TiM5xx measures from power-up
        self.latest: MeasuredScan | None = None
        self.scan_counter = 0
        self.source_failed = False
        self._t0 = self._clock()

    # ------------------------------------------------------------------ clock and scans
    @property
    def clock(self):
        """The device's monotonic clock [s] (a callable); scan times are read on it."""
        return self._clock

    def time_us(self, at: float | None = None) -> int:
        """Device time [µs since power-on] now, or at clock value ``at`` [s]; uint32 (wraps after ~71.6 min)."""
        t = self._clock() if at is None else at
        return int(round((t - self._t0) * 1e6)) & 0xFFFFFFFF

    def accept_scan(self, scan, measured_at: float | None = None) -> MeasuredScan | None:
        """Validate one scan from the source and make it the latest; None if it repeats the last index.

        Parameters
        ----------
        scan : SourceScan, or tuple ``(ranges_m[, rssi[, index]])``, or array of ranges
        measured_at : float, optional
            When the scan was taken, on :attr:`clock` [s]; now if omitted. The server passes each scan's place
            on its fixed schedule, so stamps are 1/scan_rate apart as the spinning mirror's are, whatever the
            thread's jitter.

        Raises
        ------
        InputShapeError, NonFiniteError, InputTypeError
            If the ranges or RSSI do not have the device's shape, or are not finite numbers.
        ScanValueError
            If a range lies outside [0, 65.535] m or an RSSI value outside 0..255 (what the
            telegram can carry).
        """
        src = _as_source_scan(scan)
        try:
            ranges = np.array(src.ranges_m, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputTypeError(f"scan source ranges must be numbers [m], got {type(src.ranges_m).__name__}") from None
        if ranges.shape != (self.n_beams,):
            raise InputShapeError(
                f"scan source returned ranges of shape {ranges.shape}; this device has {self.n_beams} beams"
            )
        if not np.isfinite(ranges).all():
            raise NonFiniteError("scan source returned NaN or infinite ranges; use 0 for 'no echo'")
        if (ranges < 0).any() or (ranges > 65.535).any():
            raise ScanValueError(
                f"scan source ranges must lie in [0, 65.535] m, got {ranges.min():.6g} .. {ranges.max():.6g}"
            )
        rssi = None
        if src.rssi is not None:
            try:
                rssi = np.asarray(src.rssi, dtype=np.float64)
            except (TypeError, ValueError):
                raise InputTypeError(f"scan source RSSI must be numbers, got {type(src.rssi).__name__}") from None
            if rssi.shape != (self.n_beams,):
                raise InputShapeError(
                    f"scan source RSSI must have shape ({self.n_beams},) like the ranges, got {rssi.shape}"
                )
            if not np.isfinite(rssi).all():
                raise NonFiniteError("scan source RSSI holds NaN or infinity")
            if rssi.min() < 0 or rssi.max() > 255:
                raise ScanValueError(f"scan source RSSI must lie in 0..255, got {rssi.min():g} .. {rssi.max():g}")
            rssi = np.rint(rssi).astype(np.int64)
        with self._lock:
            if src.index is not None and self.latest is not None and src.index == self.latest.source_index:
                return None
            self.scan_counter = (self.scan_counter + 1) & 0xFFFF
            ranges.setflags(write=False)
            m = MeasuredScan(
                ranges,
                rssi,
                self.scan_counter,
                self.time_us(measured_at),
                _dt.datetime.now(_dt.UTC),
                src.index,
            )
            self.latest = m
            self.source_failed = False
            return m

    def scan_telegram(self, session: Session, scan: MeasuredScan, dialect: Dialect, command: str) -> bytes:
        """The ``LMDscandata`` payload of ``scan`` for ``session`` (counts a telegram on it)."""
        with self._lock:
            cfg = copy.deepcopy(self.config)
            number = session.next_telegram_number()
        step, start, stop = cfg.output_range
        first = -(-(start - TIM5XX_START) // step)  # first beam at or after start
        last = (stop - TIM5XX_START) // step  # last beam at or before stop
        sl = slice(first, last + 1)
        rssi = None
        if cfg.scan.remission:
            rssi = scan.rssi if scan.rssi is not None else np.where(scan.ranges_m > 0, DEFAULT_REMISSION, 0)
            rssi = rssi * 257 if cfg.scan.resolution else rssi  # 8-bit scale -> 16-bit full scale
            rssi = rssi[sl]
        ident = self.identity
        return build_lmdscandata(
            scan.ranges_m[sl],
            dialect=dialect,
            command=command,
            framed=False,
            rssi=rssi,
            rssi_bits=16 if cfg.scan.resolution else 8,
            telegram_counter=number,
            scan_counter=scan.scan_counter,
            time_since_startup_us=scan.time_us,
            time_of_transmission_us=self.time_us(),
            device_number=ident.device_number,
            serial_number=int(ident.serial),
            device_status=(0, 1 if self.source_failed else 0),
            frequency_hz=self.scan_rate_hz,
            start_angle=TIM5XX_START + first * step,
            angular_step=step,
            name=cfg.location_name if cfg.scan.device_name else None,
            comment="" if cfg.scan.comment else None,
            time=ScanTime.from_datetime(scan.wall_time) if cfg.scan.time else None,
        )

    def stream_due(self, session: Session) -> bool:
        """Whether a new scan goes out on ``session``'s stream (the output rate sends every n-th)."""
        with self._lock:
            rate = self.config.scan.output_rate
        due = session.scans_seen % rate == 0
        session.scans_seen += 1
        return due

    # ------------------------------------------------------------------ requests
    def handle(self, msg: Message, session: Session) -> Reply:
        """Answer one request; the payloads are in ``msg.dialect``."""
        try:
            with self._lock:
                return self._dispatch(msg, session)
        except SopasError as refused:
            return _refusal(refused.code, msg.dialect, str(refused))
        except TelegramError as exc:
            return _refusal(_code_for(exc, msg.dialect), msg.dialect, str(exc))

    def _dispatch(self, msg: Message, session: Session) -> Reply:
        kind, name = msg.kind, msg.name
        if kind == "sRI":
            if name != "0":
                raise _refused(sopas.VARIABLE_UNKNOWNINDEX, f"variable index {name} is unknown (only 0, DeviceIdent)")
            msg.reader().expect_end()
            w = writer_for(msg.dialect)
            self._device_ident(w)
            if msg.dialect is Dialect.COLA_B:  # by index: the uint16 index follows the type directly
                return Reply((b"sRA" + (0).to_bytes(2, "big") + w.payload(),))
            return Reply((build_payload("sRA", "0", w.payload(), msg.dialect),))
        if kind == "sRN":
            readers = self._readers()
            if name not in readers:
                raise _refused(sopas.VARIABLE_UNKNOWNINDEX, f"variable {name} is unknown")
            msg.reader().expect_end()
            if name == "LMDscandata":
                return Reply((self._poll(msg, session),))
            return self._answer(msg, "sRA", name, readers[name])
        if kind == "sWN":
            writer = self._writers().get(name)
            if writer is None:
                code = sopas.VARIABLE_WRITE_ACCESSDENIED if name in self._readers() else sopas.VARIABLE_UNKNOWNINDEX
                raise _refused(code, f"variable {name} cannot be written")
            if session.access_level < 3:
                raise _refused(sopas.VARIABLE_WRITE_ACCESSDENIED, f"writing {name} needs access level 3")
            writer(msg.reader())
            return Reply((build_payload("sWA", name, b"", msg.dialect, trailing_space=True),))
        if kind == "sMN":
            return self._method(msg, session)
        if kind == "sEN":
            if name != "LMDscandata":
                raise _refused(sopas.EVENTREG_UNKNOWNINDEX, f"event {name} is unknown")
            r = msg.reader()
            on = r.uint(8, "subscribe")
            r.expect_end()
            if on not in (0, 1):
                raise _refused(sopas.LOCALCONDITIONFAILED, f"sEN LMDscandata takes 0 or 1, got {on}")
            session.streaming, session.stream_dialect, session.scans_seen = bool(on), msg.dialect, 0
            return self._answer(msg, "sEA", name, lambda w: w.uint(on, 8))
        raise _refused(sopas.UNKNOWN_COLA_COMMAND, f"command type {kind} is not a request this device serves")

    def _answer(self, msg: Message, kind: str, name: str, fill) -> Reply:
        w = writer_for(msg.dialect)
        fill(w)
        return Reply((build_payload(kind, name, w.payload(), msg.dialect, trailing_space=True),))

    def _poll(self, msg: Message, session: Session) -> bytes:
        if self.latest is None:
            raise _refused(sopas.METHODIN_SERVER_BUSY, "no scan measured yet")
        return self.scan_telegram(session, self.latest, msg.dialect, "sRA")

    # ------------------------------------------------------------------ variables
    def _readers(self) -> dict:
        c, ident = self.config, self.identity
        return {
            "DeviceIdent": self._device_ident,
            "SerialNumber": lambda w: w.string(ident.serial),
            "FirmwareVersion": lambda w: w.string(ident.firmware),
            "SCdevicestate": lambda w: w.uint(2 if self.source_failed else 1, 8),
            "ODoprh": lambda w: w.uint(ident.operating_hours, 32),
            "ODpwrc": lambda w: w.uint(ident.power_on_count, 32),
            "LocationName": lambda w: w.string(c.location_name),
            "LMPoutputRange": lambda w: (
                w.uint(1, 16).uint(c.output_range[0], 32).int(c.output_range[1], 32).int(c.output_range[2], 32)
            ),
            "LMDscandatacfg": c.scan.write,
            "EIHstCola": lambda w: w.uint(c.cola_dialect, 8),
            "LFPparticle": lambda w: w.uint(c.particle_filter[0], 8).uint(c.particle_filter[1], 16),
            "LFPmeanfilter": lambda w: w.uint(c.mean_filter[0], 8).uint(c.mean_filter[1], 16).uint(c.mean_filter[2], 8),
            "LMDscandata": None,  # the poll, answered with a scan telegram
        }

    def _device_ident(self, w) -> None:
        w.string(self.identity.device_type).string(self.identity.firmware)

    def _writers(self) -> dict:
        return {
            "LMPoutputRange": self._write_output_range,
            "LMDscandatacfg": self._write_scandatacfg,
            "EIHstCola": self._write_cola,
            "LocationName": self._write_location,
            "LFPparticle": self._write_particle,
            "LFPmeanfilter": self._write_mean,
        }

    def _write_output_range(self, r) -> None:
        sectors = r.uint(16, "number of sectors")
        step, start, stop = r.uint(32, "angular step"), r.int(32, "start angle"), r.int(32, "stop angle")
        r.expect_end()
        if sectors != 1:
            raise _refused(sopas.LOCALCONDITIONFAILED, f"the TiM5xx has one output sector, got {sectors}")
        if step != self.step:
            raise _refused(sopas.LOCALCONDITIONFAILED, f"angular step must stay {self.step} (1/10000 deg), got {step}")
        if not TIM5XX_START <= start <= stop <= TIM5XX_STOP:
            raise _refused(
                sopas.LOCALCONDITIONFAILED,
                f"need {TIM5XX_START} <= start <= stop <= {TIM5XX_STOP}, got {start}, {stop}",
            )
        if (stop - TIM5XX_START) // step < -(-(start - TIM5XX_START) // step):
            raise _refused(sopas.LOCALCONDITIONFAILED, "the output range holds no beam")
        self.config.output_range = (step, start, stop)

    def _write_scandatacfg(self, r) -> None:
        cfg = ScanDataConfig.read(r)
        why = cfg.problem()
        if why:
            raise _refused(sopas.LOCALCONDITIONFAILED, why)
        self.config.scan = cfg

    def _write_cola(self, r) -> None:
        value = r.uint(8, "dialect")
        r.expect_end()
        if value not in (0, 1):
            raise _refused(sopas.LOCALCONDITIONFAILED, f"EIHstCola takes 0 (CoLa A) or 1 (CoLa B), got {value}")
        self.config.cola_dialect = value

    def _write_location(self, r) -> None:
        name = r.string("location name")
        r.expect_end()
        if len(name) > MAX_LOCATION_NAME:
            raise _refused(
                sopas.LOCALCONDITIONFAILED,
                f"LocationName holds at most {MAX_LOCATION_NAME} characters, got {len(name)}",
            )
        self.config.location_name = name

    def _write_particle(self, r) -> None:
        on, threshold = r.uint(8, "enable"), r.uint(16, "threshold")
        r.expect_end()
        if on not in (0, 1):
            raise _refused(sopas.LOCALCONDITIONFAILED, f"LFPparticle enable must be 0 or 1, got {on}")
        self.config.particle_filter = (on, threshold)

    def _write_mean(self, r) -> None:
        on, n, last = r.uint(8, "enable"), r.uint(16, "number of scans"), r.uint(8, "reserved")
        r.expect_end()
        if on not in (0, 1) or n < 1:
            raise _refused(sopas.LOCALCONDITIONFAILED, f"LFPmeanfilter needs enable 0/1 and >= 1 scans, got {on}, {n}")
        self.config.mean_filter = (on, n, last)

    # ------------------------------------------------------------------ methods
    def _method(self, msg: Message, session: Session) -> Reply:
        name, r = msg.name, msg.reader()
        if name == "SetAccessMode":
            level, password = r.uint(8, "user level"), r.uint(32, "password")
            r.expect_end()
            ok = PASSWORDS.get(level) == password
            if ok:
                session.access_level = level
            return self._answer(msg, "sAN", name, lambda w: w.uint(1 if ok else 0, 8))
        if name == "Run":
            r.expect_end()
            session.access_level = 0  # "log out / apply"
            return self._answer(msg, "sAN", name, lambda w: w.uint(1, 8))
        protected = {"LMCstartmeas": 0, "LMCstopmeas": 0, "mEEwriteall": 1, "mSCreboot": None}
        if name not in protected:
            raise _refused(sopas.METHODIN_UNKNOWNINDEX, f"method {name} is unknown")
        if session.access_level < 3:
            raise _refused(sopas.METHODIN_ACCESSDENIED, f"method {name} needs access level 3")
        r.expect_end()
        if name == "LMCstartmeas":
            self.measuring = True
        elif name == "LMCstopmeas":
            self.measuring = False
        elif name == "mEEwriteall":
            self._saved = copy.deepcopy(self.config)
        elif name == "mSCreboot":
            return Reply((build_payload("sAN", name, b"", msg.dialect, trailing_space=False),), reboot=True)
        result = protected[name]
        return self._answer(msg, "sAN", name, lambda w: w.uint(result, 8))

    def reboot(self) -> None:
        """Restart: the saved configuration comes back, counters and the µs clock restart."""
        with self._lock:
            self.identity = replace(self.identity, power_on_count=self.identity.power_on_count + 1)
            self._power_on()

    def mark_source_failed(self) -> None:
        """The scan source failed: SCdevicestate reads 2 (error) and telegrams carry status ``0 1``."""
        with self._lock:
            self.source_failed = True


def _refusal(code: int, dialect: Dialect, why: str) -> Reply:
    params = writer_for(dialect).uint(code, 16).payload()
    return Reply(
        (build_payload("sFA", "", params, dialect),), note=f"sFA {code} ({sopas.sopas_error_name(code)}): {why}"
    )


def _code_for(exc: TelegramError, dialect: Dialect) -> int:
    """sFA code for a request whose parameters could not be read (this simulator's choice)."""
    if exc.reason == "truncated":
        return sopas.BUFFER_UNDERFLOW
    if exc.reason == "trailing":
        return sopas.BUFFER_OVERFLOW
    if exc.reason == "syntax":
        return sopas.COLA_A_INVALID_CHARACTER if dialect is Dialect.COLA_A else sopas.LOCALCONDITIONFAILED
    if exc.reason == "range" and dialect is Dialect.COLA_A:
        return sopas.COLA_A_VALUE_OVERFLOW
    return sopas.LOCALCONDITIONFAILED


def _as_source_scan(scan) -> SourceScan:
    if isinstance(scan, SourceScan):
        return scan
    if isinstance(scan, tuple):
        if not 1 <= len(scan) <= 3:
            raise InputTypeError(f"a scan source tuple is (ranges_m[, rssi[, index]]), got {len(scan)} items")
        return SourceScan(*scan)
    if isinstance(scan, np.ndarray):
        return SourceScan(scan)
    raise InputTypeError(f"scan source must return a SourceScan, a tuple or an array, got {type(scan).__name__}")


__all__ = [
    "TimDevice",
    "TimIdentity",
    "DeviceConfig",
    "Session",
    "SourceScan",
    "MeasuredScan",
    "Reply",
    "PASSWORDS",
    "TIM5XX_STOP",
    "DEFAULT_REMISSION",
]
