"""Decoding of ``LMDscandata`` telegrams (SICK's telegram listing) into :class:`~.scan.TimScan`.

One layout, read through a dialect-specific cursor (:mod:`.codec`), so CoLa A and CoLa B share
every check. Field order: version, device number, serial number, device status (2 x uint8),
telegram and scan counters, time since start-up and of transmission [µs], input and output status
(2 x uint8 each), reserved byte A (uint16), scanning frequency (1/100 Hz), measurement frequency
(100 Hz), encoders (count + per encoder uint32 position and uint16 speed), the 16-bit channels
(count + per channel: name, float32 scale, float32 offset, int32 start angle, uint16 step, uint16
count, data), the 8-bit channels (same header, uint8 data), then the trailer: position flag,
name flag [+ string], comment flag [+ string], time flag [+ uint16 year, 5 x uint8 month .. second,
uint32 µs], event flag.
"""

from __future__ import annotations

import re

import numpy as np

from ...errors import InputTypeError, ProtocolError, TelegramError
from .framing import COLA_B_MAGIC, STX, Dialect, Frame, decode_frame
from .scan import ANGLE_UNIT_DEG, SICK_TO_ROS_DEG, Encoder, ScanTime, TimScan
from .sopas import Message, parse_message

SCAN_COMMANDS = ("sRA", "sSN")
_CHANNEL = re.compile(r"(DIST|RSSI|ANGL)[1-5]\Z")
#: Upper bound on the channel count (a TiM5xx sends 1 or 2; LMS devices up to 5 echoes + RSSI).
MAX_CHANNELS = 10
MAX_ENCODERS = 8


def parse_lmdscandata(telegram, dialect: Dialect | None = None) -> TimScan:
    """Decode one ``LMDscandata`` telegram.

    Parameters
    ----------
    telegram : bytes or str
        A whole frame of either dialect (``02 ... 03`` or ``02020202 len ... crc``), or just its
        payload (``sRA LMDscandata ...`` / ``sSN LMDscandata ...``); ``str`` is CoLa A.
    dialect : Dialect, optional
        Dialect of a bare payload; guessed if omitted (CoLa A payloads are printable ASCII,
        CoLa B payloads are not: their version field starts with a 0x00 byte).

    Returns
    -------
    TimScan

    Raises
    ------
    FramingError
        A frame with a bad checksum, length or delimiter.
    TelegramError
        A field is missing, truncated, malformed, out of range or inconsistent with another
        (the message and ``err.field`` name it).
    ProtocolError
        The telegram is not an ``sRA``/``sSN LMDscandata`` telegram.
    """
    return decode_scan_message(_to_message(telegram, dialect))


def _to_message(telegram, dialect: Dialect | None) -> Message:
    if isinstance(telegram, str):
        if dialect is Dialect.COLA_B:
            raise InputTypeError("a str telegram is CoLa A text; pass CoLa B telegrams as bytes")
        try:
            telegram = telegram.encode("ascii")
        except UnicodeEncodeError:
            raise TelegramError("CoLa A telegram holds non-ASCII characters", "payload", "syntax") from None
        dialect = Dialect.COLA_A
    if not isinstance(telegram, (bytes, bytearray, memoryview)):
        raise InputTypeError(f"telegram must be bytes or str, got {type(telegram).__name__}")
    data = bytes(telegram)
    if data.startswith(COLA_B_MAGIC) or data[:1] == bytes((STX,)):
        frame = decode_frame(data)
    else:
        if dialect is None:
            dialect = Dialect.COLA_A if all(0x20 <= b <= 0x7E for b in data) else Dialect.COLA_B
        frame = Frame(dialect, data)
    return parse_message(frame)


def decode_scan_message(msg: Message) -> TimScan:
    """Decode the parameters of an already split ``sRA``/``sSN LMDscandata`` :class:`~.sopas.Message`."""
    if msg.kind not in SCAN_COMMANDS or msg.name != "LMDscandata":
        raise ProtocolError(f"expected an sRA or sSN LMDscandata telegram, got '{msg.kind} {msg.name}'")
    r = msg.reader("LMDscandata")
    head = _header(r)
    encoders = _encoders(r)
    channels = _channels(r, 16) + _channels(r, 8)
    dist, rssi, extra = _pick_channels(channels)
    trailer = _trailer(r)
    r.expect_end()
    ranges = _ranges_m(dist)
    n = ranges.size
    start_deg = dist["start"] * ANGLE_UNIT_DEG
    step_deg = dist["step"] * ANGLE_UNIT_DEG
    angles = np.deg2rad(start_deg + step_deg * np.arange(n) + SICK_TO_ROS_DEG)
    ranges.setflags(write=False)
    angles.setflags(write=False)
    rssi_values = None
    if rssi is not None:
        rssi_values = rssi["data"]
        rssi_values.setflags(write=False)
    return TimScan(
        ranges_m=ranges,
        angles_rad=angles,
        rssi=rssi_values,
        rssi_bits=None if rssi is None else rssi["bits"],
        command=msg.kind,
        dialect=msg.dialect,
        encoders=encoders,
        scale_factor=dist["scale"],
        scale_offset=dist["offset"],
        start_angle_sick_deg=start_deg,
        angular_step_deg=step_deg,
        extra_channels=extra,
        **head,
        **trailer,
    )


def _header(r) -> dict:
    h = {
        "version": r.uint(16, "version number"),
        "device_number": r.uint(16, "device number"),
        "serial_number": r.uint(32, "serial number"),
        "device_status": (r.uint(8, "device status [0]"), r.uint(8, "device status [1]")),
        "telegram_counter": r.uint(16, "telegram counter"),
        "scan_counter": r.uint(16, "scan counter"),
        "time_since_startup_us": r.uint(32, "time since start-up"),
        "time_of_transmission_us": r.uint(32, "time of transmission"),
        "input_status": (r.uint(8, "input status [0]"), r.uint(8, "input status [1]")),
        "output_status": (r.uint(8, "output status [0]"), r.uint(8, "output status [1]")),
        "layer_angle": r.uint(16, "reserved byte A"),
    }
    h["frequency_hz"] = r.uint(32, "scanning frequency") / 100.0
    h["measurement_frequency_hz"] = r.uint(32, "measurement frequency") * 100.0
    return h


def _encoders(r) -> tuple[Encoder, ...]:
    n = r.uint(16, "number of encoders")
    if n > MAX_ENCODERS:
        raise TelegramError(
            f"LMDscandata: field 'number of encoders' = {n}; at most {MAX_ENCODERS} are allowed",
            "number of encoders",
            "range",
        )
    return tuple(Encoder(r.uint(32, f"encoder {i} position"), r.uint(16, f"encoder {i} speed")) for i in range(n))


def _channels(r, bits: int) -> list[dict]:
    what = f"number of {bits}-bit channels"
    n = r.uint(16, what)
    if n > MAX_CHANNELS:
        raise TelegramError(f"LMDscandata: field '{what}' = {n}; at most {MAX_CHANNELS} are allowed", what, "range")
    out = []
    for i in range(n):
        label = f"{bits}-bit channel {i}"
        name = r.fixed(5, f"{label} content")
        if not _CHANNEL.match(name):
            raise TelegramError(
                f"LMDscandata: field '{label} content' = {name!r}; expected DIST1..5, RSSI1..5 or ANGL1..5",
                f"{label} content",
                "syntax",
            )
        ch = {
            "name": name,
            "bits": bits,
            "scale": r.float32(f"{name} scale factor"),
            "offset": r.float32(f"{name} scale offset"),
            "start": r.int(32, f"{name} start angle"),
            "step": r.uint(16, f"{name} angular step"),
        }
        count = r.uint(16, f"{name} number of data")
        if count == 0:
            raise TelegramError(
                f"LMDscandata: field '{name} number of data' = 0; a channel holds at least 1 value",
                f"{name} number of data",
                "range",
            )
        ch["data"] = r.uint_array(count, bits, f"{name} data")
        out.append(ch)
    return out


def _pick_channels(channels: list[dict]) -> tuple[dict, dict | None, tuple[str, ...]]:
    """DIST1 (required), RSSI1 (optional) and the names of the others (kept out of TimScan)."""
    by_name: dict[str, dict] = {}
    for ch in channels:
        if ch["name"] in by_name:
            raise TelegramError(
                f"LMDscandata: channel {ch['name']} appears twice", f"{ch['name']} content", "inconsistent"
            )
        by_name[ch["name"]] = ch
    dist = by_name.get("DIST1")
    if dist is None:
        raise TelegramError(
            f"LMDscandata: no DIST1 channel (got {sorted(by_name) or 'none'}); DIST1 carries the ranges",
            "16-bit channel 0 content",
            "inconsistent",
        )
    if dist["bits"] != 16:
        raise TelegramError(
            "LMDscandata: DIST1 must be a 16-bit channel, it came as an 8-bit one", "DIST1 content", "inconsistent"
        )
    if dist["step"] == 0:
        raise TelegramError(
            "LMDscandata: field 'DIST1 angular step' = 0; beams must be apart", "DIST1 angular step", "range"
        )
    rssi = by_name.get("RSSI1")
    if rssi is not None:
        for key, label in (("data", "number of data"), ("start", "start angle"), ("step", "angular step")):
            a, b = rssi[key], dist[key]
            same = a.size == b.size if key == "data" else a == b
            if not same:
                shown = (a.size, b.size) if key == "data" else (a, b)
                raise TelegramError(
                    f"LMDscandata: field 'RSSI1 {label}' = {shown[0]} differs from DIST1's {shown[1]}; "
                    "the remission channel must describe the same beams",
                    f"RSSI1 {label}",
                    "inconsistent",
                )
    extra = tuple(name for name in by_name if name not in ("DIST1", "RSSI1"))
    return dist, rssi, extra


def _ranges_m(dist: dict) -> np.ndarray:
    scale, offset = dist["scale"], dist["offset"]
    if not scale > 0.0:
        raise TelegramError(
            f"LMDscandata: field 'DIST1 scale factor' = {scale}; it must be > 0", "DIST1 scale factor", "range"
        )
    raw = dist["data"]
    mm = raw * scale + offset
    ranges = np.where(raw > 0, mm / 1000.0, 0.0)  # 0 = no echo, whatever the offset
    if (ranges < 0.0).any() or not np.isfinite(ranges).all():
        raise TelegramError(
            f"LMDscandata: DIST1 with scale {scale} and offset {offset} mm gives negative or non-finite ranges",
            "DIST1 scale offset",
            "range",
        )
    return ranges.astype(np.float64, copy=False)


def _trailer(r) -> dict:
    position = r.uint(16, "position flag")
    if position != 0:
        raise TelegramError(
            f"LMDscandata: field 'position flag' = {position}; only 0 is supported "
            "(the TiM5xx never sends a position block)",
            "position flag",
            "range",
        )
    name = _optional_string(r, "name")
    comment = _optional_string(r, "comment")
    time = None
    flag = r.uint(16, "time flag")
    if flag == 1:
        time = ScanTime(
            r.uint(16, "year"),
            r.uint(8, "month"),
            r.uint(8, "day"),
            r.uint(8, "hour"),
            r.uint(8, "minute"),
            r.uint(8, "second"),
            r.uint(32, "microsecond"),
        )
        _check_time(time)
    elif flag != 0:
        raise TelegramError(f"LMDscandata: field 'time flag' = {flag}; must be 0 or 1", "time flag", "range")
    event = r.uint(16, "event flag")
    if event != 0:
        raise TelegramError(
            f"LMDscandata: field 'event flag' = {event}; only 0 is supported (the TiM5xx sends no event block)",
            "event flag",
            "range",
        )
    return {"position_flag": position, "name": name, "comment": comment, "time": time, "event_flag": event}


def _optional_string(r, what: str) -> str | None:
    flag = r.uint(16, f"{what} flag")
    if flag == 0:
        return None
    if flag != 1:
        raise TelegramError(f"LMDscandata: field '{what} flag' = {flag}; must be 0 or 1", f"{what} flag", "range")
    return r.string(f"device {what}" if what == "name" else what)


def _check_time(t: ScanTime) -> None:
    limits = (
        ("month", 1, 12),
        ("day", 1, 31),
        ("hour", 0, 23),
        ("minute", 0, 59),
        ("second", 0, 60),
        ("microsecond", 0, 999_999),
    )
    for key, lo, hi in limits:
        v = getattr(t, key)
        if not lo <= v <= hi:
            raise TelegramError(f"LMDscandata: field '{key}' = {v} is outside {lo}..{hi}", key, "range")


__all__ = ["parse_lmdscandata", "decode_scan_message", "SCAN_COMMANDS"]
