"""Encoding of ``LMDscandata`` telegrams in either dialect (the simulated device and the tests).

The exact mirror of :mod:`.parser`: ``parse_lmdscandata(build_lmdscandata(r, ...))`` gives back
``r`` to the millimetre.
"""

from __future__ import annotations

import datetime as _dt
import math

import numpy as np

from ...errors import InputShapeError, InputTypeError, NonFiniteError, TelegramError
from .codec import writer_for
from .framing import Dialect, encode_frame
from .scan import Encoder, ScanTime
from .sopas import build_payload

#: TiM5xx beam grids: beam count -> angular step [1/10000 deg] (the TiM5xx data sheets).
TIM5XX_STEPS = {811: 3333, 271: 10000}
#: First beam of a TiM5xx [1/10000 deg, SICK convention] = -45 deg.
TIM5XX_START = -450000


def measurement_frequency_field(frequency_hz: float, step: int) -> int:
    """Spot-to-spot frequency field [100 Hz units] of a mirror that turns once per scan.

    The TiM5xx mirror turns 360 deg per scan, so beams follow at ``f * 360 / step`` Hz:
    54 (5.4 kHz) at 1 deg and 162 (16.2 kHz) at 0.3333 deg for 15 Hz, as the devices report.
    """
    return int(round(frequency_hz * 360.0 / (step * 1e-4) / 100.0))


def build_lmdscandata(
    ranges_m,
    *,
    dialect: Dialect = Dialect.COLA_A,
    command: str = "sSN",
    framed: bool = True,
    rssi=None,
    rssi_bits: int = 8,
    telegram_counter: int = 0,
    scan_counter: int = 0,
    time_since_startup_us: int = 0,
    time_of_transmission_us: int = 0,
    version: int = 1,
    device_number: int = 1,
    serial_number: int = 0,
    device_status=(0, 0),
    input_status=(0, 0),
    output_status=(0, 0),
    layer_angle: int = 0,
    frequency_hz: float = 15.0,
    measurement_frequency: int | None = None,
    start_angle: int = TIM5XX_START,
    angular_step: int | None = None,
    scale_factor: float = 1.0,
    scale_offset: float = 0.0,
    encoders=(),
    name: str | None = None,
    comment: str | None = None,
    time: ScanTime | _dt.datetime | None = None,
) -> bytes:
    """Encode one scan as an ``LMDscandata`` telegram.

    Parameters
    ----------
    ranges_m : array_like, shape (n,)
        Ranges [m], 0 = no echo; finite, >= 0, at most 65.535 m x scale factor. Rounded to the
        nearest count of the telegram's resolution (1 mm x scale factor, ties to even); a positive
        range that would round to 0 (no echo) raises.
    dialect : Dialect
    command : {"sSN", "sRA"}
        Streamed event or poll reply.
    framed : bool
        Return the whole frame (default) or only its payload.
    rssi : array_like of int, shape (n,), optional
        Remission values for an ``RSSI1`` channel: 0..255 (``rssi_bits=8``, an 8-bit channel, the
        TiM5xx default) or 0..65535 (``rssi_bits=16``, sent as a second 16-bit channel).
    telegram_counter, scan_counter : int
        uint16 (the caller wraps them).
    time_since_startup_us, time_of_transmission_us : int
        Device clock [µs] (uint32; the caller wraps it).
    frequency_hz : float
        Scanning frequency [Hz]; sent in 1/100 Hz.
    measurement_frequency : int, optional
        Field value in 100 Hz units; default :func:`measurement_frequency_field`.
    start_angle : int
        First beam [1/10000 deg], SICK convention (ROS angle + 90 deg); default -450000 (-45 deg).
    angular_step : int, optional
        Beam spacing [1/10000 deg]; default 3333 for 811 beams, 10000 for 271 (others must give it).
    scale_factor, scale_offset : float
        DIST1 scaling: ``mm = raw * scale_factor + scale_offset``.
    encoders : sequence of Encoder or (position, speed)
    name, comment : str, optional
        Device name / comment blocks (flag 1 + string) when given; flag 0 when None.
    time : ScanTime or datetime, optional
        Date/time block when given.

    Returns
    -------
    bytes
        The telegram.

    Raises
    ------
    InputShapeError, NonFiniteError, TelegramError
        Bad ranges or RSSI, or a value that does not fit its field.
    """
    if command not in ("sSN", "sRA"):
        raise TelegramError(f"command must be 'sSN' (stream) or 'sRA' (poll reply), got {command!r}", "command type")
    if not isinstance(dialect, Dialect):
        raise InputTypeError(f"dialect must be a Dialect, got {dialect!r}")
    raw = _raw_distances(ranges_m, scale_factor, scale_offset)
    n = raw.size
    step = _step(n, angular_step)
    if measurement_frequency is None:
        measurement_frequency = measurement_frequency_field(frequency_hz, step)
    w = writer_for(dialect)
    w.uint(version, 16, "version number").uint(device_number, 16, "device number")
    w.uint(serial_number, 32, "serial number")
    _pair(w, device_status, "device status")
    w.uint(telegram_counter, 16, "telegram counter").uint(scan_counter, 16, "scan counter")
    w.uint(time_since_startup_us, 32, "time since start-up").uint(time_of_transmission_us, 32, "time of transmission")
    _pair(w, input_status, "input status")
    _pair(w, output_status, "output status")
    w.uint(layer_angle, 16, "reserved byte A")
    w.uint(_hundredths(frequency_hz), 32, "scanning frequency")
    w.uint(measurement_frequency, 32, "measurement frequency")
    _encoders(w, encoders)
    rssi_raw = None if rssi is None else _rssi(rssi, n, rssi_bits)
    sixteen = [("DIST1", scale_factor, scale_offset, raw)]
    if rssi_raw is not None and rssi_bits == 16:
        sixteen.append(("RSSI1", 1.0, 0.0, rssi_raw))
    _channel_block(w, sixteen, 16, start_angle, step)
    eight = [("RSSI1", 1.0, 0.0, rssi_raw)] if rssi_raw is not None and rssi_bits == 8 else []
    _channel_block(w, eight, 8, start_angle, step)
    w.uint(0, 16, "position flag")
    _optional_string(w, name, "name")
    _optional_string(w, comment, "comment")
    _time(w, time)
    w.uint(0, 16, "event flag")
    payload = build_payload(command, "LMDscandata", w.payload(), dialect)
    return encode_frame(payload, dialect) if framed else payload


def _raw_distances(ranges_m, scale: float, offset: float) -> np.ndarray:
    try:
        r = np.asarray(ranges_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputTypeError("ranges_m must be an array of numbers [m]") from None
    if r.ndim != 1 or r.size == 0:
        raise InputShapeError(f"ranges_m must have shape (n,) with n >= 1, got {r.shape}")
    if not np.isfinite(r).all():
        raise NonFiniteError("ranges_m holds NaN or infinity; use 0 for 'no echo'")
    if (r < 0.0).any():
        raise TelegramError(
            f"ranges_m holds negative values (min {r.min():.6g} m); ranges are >= 0, 0 = no echo", "DIST1 data"
        )
    if not (math.isfinite(scale) and scale > 0.0 and math.isfinite(offset)):
        raise TelegramError(
            f"scale factor must be finite and > 0 and the offset finite, got {scale}, {offset}", "DIST1 scale factor"
        )
    counts = np.rint((r * 1000.0 - offset) / scale)
    hit = r > 0.0
    if (counts[hit] < 1).any():
        bad = r[hit][counts[hit] < 1].min()
        raise TelegramError(
            f"range {bad:.6g} m is positive but rounds to no echo at {scale} mm per count", "DIST1 data"
        )
    if (counts > 0xFFFF).any():
        top = (0xFFFF * scale + offset) / 1000.0
        raise TelegramError(f"range {r.max():.6g} m exceeds the uint16 field ({top:.6g} m at this scale)", "DIST1 data")
    return np.where(hit, counts, 0).astype(np.int64)


def _step(n: int, angular_step: int | None) -> int:
    if angular_step is None:
        if n not in TIM5XX_STEPS:
            raise InputShapeError(f"{n} beams is not a TiM5xx grid ({sorted(TIM5XX_STEPS)}); give angular_step")
        return TIM5XX_STEPS[n]
    is_int = isinstance(angular_step, (int, np.integer)) and not isinstance(angular_step, bool)
    if not is_int or not 0 < angular_step <= 0xFFFF:
        raise TelegramError(
            f"angular_step must be an int in 1..65535 [1/10000 deg], got {angular_step!r}", "DIST1 angular step"
        )
    return int(angular_step)


def _hundredths(frequency_hz: float) -> int:
    f = float(frequency_hz)
    if not (math.isfinite(f) and f >= 0.0):
        raise TelegramError(f"frequency_hz must be finite and >= 0, got {frequency_hz}", "scanning frequency")
    return int(round(f * 100.0))


def _pair(w, pair, field: str) -> None:
    try:
        a, b = pair
    except (TypeError, ValueError):
        raise InputTypeError(f"{field} must be a pair of ints (two status bytes), got {pair!r}") from None
    w.uint(a, 8, f"{field} [0]").uint(b, 8, f"{field} [1]")


def _encoders(w, encoders) -> None:
    encs = [e if isinstance(e, Encoder) else Encoder(*e) for e in encoders]
    w.uint(len(encs), 16, "number of encoders")
    for i, e in enumerate(encs):
        w.uint(e.position, 32, f"encoder {i} position").uint(e.speed, 16, f"encoder {i} speed")


def _rssi(rssi, n: int, bits: int) -> np.ndarray:
    if bits not in (8, 16):
        raise TelegramError(f"rssi_bits must be 8 or 16, got {bits!r}", "RSSI1")
    a = np.asarray(rssi)
    if a.shape != (n,):
        raise InputShapeError(f"rssi must have the shape of ranges_m ({n},), got {a.shape}")
    if not np.issubdtype(a.dtype, np.integer) and (not np.isfinite(a).all() or (a != np.rint(a)).any()):
        raise TelegramError("rssi must hold integers", "RSSI1 data")
    a = a.astype(np.int64)
    if a.size and (a.min() < 0 or a.max() > (1 << bits) - 1):
        raise TelegramError(
            f"rssi values must lie in 0..{(1 << bits) - 1} for a {bits}-bit channel (min {a.min()}, max {a.max()})",
            "RSSI1 data",
        )
    return a


def _channel_block(w, channels, bits: int, start: int, step: int) -> None:
    w.uint(len(channels), 16, f"number of {bits}-bit channels")
    for name, scale, offset, data in channels:
        w.fixed(name, 5, f"{name} content")
        w.float32(scale, f"{name} scale factor").float32(offset, f"{name} scale offset")
        w.int(start, 32, f"{name} start angle").uint(step, 16, f"{name} angular step")
        w.uint(data.size, 16, f"{name} number of data")
        w.uint_array(data, bits, f"{name} data")


def _optional_string(w, text: str | None, what: str) -> None:
    if text is None:
        w.uint(0, 16, f"{what} flag")
    else:
        w.uint(1, 16, f"{what} flag").string(text, what)


def _time(w, t) -> None:
    if t is None:
        w.uint(0, 16, "time flag")
        return
    if isinstance(t, _dt.datetime):
        t = ScanTime.from_datetime(t)
    if not isinstance(t, ScanTime):
        raise InputTypeError(f"time must be a ScanTime or datetime, got {type(t).__name__}")
    w.uint(1, 16, "time flag").uint(t.year, 16, "year")
    for key in ("month", "day", "hour", "minute", "second"):
        w.uint(getattr(t, key), 8, key)
    w.uint(t.microsecond, 32, "microsecond")


__all__ = ["build_lmdscandata", "measurement_frequency_field", "TIM5XX_STEPS", "TIM5XX_START"]
