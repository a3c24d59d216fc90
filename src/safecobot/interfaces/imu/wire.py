"""The IMU stream's wire format: one UDP datagram per sample (or per instant), version 1.

Byte order is **little-endian** throughout (the byte order of x86 and ARM hosts, so a C or numpy
reader needs no swapping); records are packed without padding. Layout (``docs/imu-stream.md``
gives it byte by byte)::

    header (20 bytes)
      0  4s   magic b"SCIM"
      4  u8   version (1)
      5  u8   record count n (1 .. MAX_RECORDS)
      6  u16  reserved, 0
      8  u32  session: random per sender instance (a new value means the sender restarted)
     12  f64  send time [s], sender's UNIX clock (time.time())
    n records (64, 88 or 112 bytes each)
      0  u16  sensor id
      2  u8   flags: bit 0 accelerometer present, bit 1 gyro present, others 0
      3  u8   frame tag of the orientation (:class:`Frame`)
      4  u32  sequence number, per sensor, wraps at 2**32
      8  16s  sensor name, ASCII [A-Za-z0-9_.-], NUL-padded
     24  f64  sensor time [s] (the sensor's own clock, the simulation time on the twin)
     32  f64  qw, qx, qy, qz  (4 x f64): orientation of the sensor in ``frame``
     64  f64  ax, ay, az  [m/s^2] specific force in the sensor frame   (if flag bit 0)
     ..  f64  gx, gy, gz  [rad/s] angular velocity in the sensor frame (if flag bit 1)

Every float is float64, so a float64 quaternion (the twin's) crosses the wire bit for bit and a
float32 one (Xsens, BNO055 after scaling) is held exactly.
"""

from __future__ import annotations

import enum
import math
import re
import struct
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..._checks import finite_scalar
from ...errors import ImuStreamError, InputShapeError, InputTypeError, NonFiniteError

MAGIC = b"SCIM"
VERSION = 1
HEADER = struct.Struct("<4sBBHId")
RECORD = struct.Struct("<HBBI16sd4d")
VEC3 = struct.Struct("<3d")
HEADER_SIZE = HEADER.size  # 20
RECORD_SIZE = RECORD.size  # 64, without the optional channels
FLAG_ACC = 0x01
FLAG_GYRO = 0x02
_KNOWN_FLAGS = FLAG_ACC | FLAG_GYRO
#: Largest datagram [bytes]: an Ethernet MTU (1500) less IPv4 (20) and UDP (8) headers, so a
#: datagram is never fragmented (a lost fragment loses the whole datagram).
MAX_DATAGRAM_SIZE = 1472
#: Records that always fit one datagram, even with both optional channels (12).
MAX_RECORDS = (MAX_DATAGRAM_SIZE - HEADER_SIZE) // (RECORD_SIZE + 2 * VEC3.size)
NAME_SIZE = 16
SEQUENCE_MODULUS = 1 << 32
#: Default tolerance on | |q| - 1 | of a received quaternion: accepts float32 and 1Q14 (BNO055)
#: quantisation (~1e-4), rejects a wrong scale or a garbled value.
NORM_TOL = 1e-3
#: |q|^2 within this of 1 counts as unit already (float64 rounding of a normalised quaternion is
#: ~2 eps): such a quaternion is passed on unchanged, so float64 senders round-trip bit for bit.
_UNIT_EXACT = 8 * np.finfo(np.float64).eps
_NAME_RE = re.compile(rb"[A-Za-z0-9_.\-]{1,16}")

#: Sensor ids of the thesis' five IMUs (thesis sec. 3.2.2: 1 chest, 2-3 left upper arm / forearm,
#: 4-5 right upper arm / forearm), keyed by the names ``safecobot.sim.imus`` uses.
THESIS_SENSOR_IDS = {"chest": 1, "upper_arm_left": 2, "forearm_left": 3, "upper_arm_right": 4, "forearm_right": 5}


class Frame(enum.IntEnum):
    """Reference frame of a streamed orientation (the frame the sensor's axes are given in).

    ``SENSOR_REFERENCE``: the sensor's own reference frame, as its fusion defines it (e.g. a 9-axis
    IMU's gravity-aligned, magnetic-north frame, or a 6-axis IMU's start frame); its heading must be
    calibrated before use. The twin's IMUs report in this frame: z up, heading unknown.
    ``ENU`` / ``NED`` / ``NWU``: absolute geographic frames (Xsens default ENU, MAVLink NED).
    ``ROBOT_BASE``: already calibrated into the robot base frame.
    """

    SENSOR_REFERENCE = 0
    ENU = 1
    NED = 2
    NWU = 3
    ROBOT_BASE = 4


_FRAMES = {f.value: f for f in Frame}


def _frame(value, where: str = "") -> Frame:
    if isinstance(value, Frame):
        return value
    try:
        return _FRAMES[value]
    except (KeyError, TypeError):
        raise ImuStreamError(
            f"{where + ': ' if where else ''}unknown frame tag {value!r}; known: "
            + ", ".join(f"{f.value} = {f.name}" for f in Frame)
        ) from None


def _int_in(value, lo: int, hi: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"{what} must be an int, got {type(value).__name__}")
    if not lo <= value <= hi:
        raise ImuStreamError(f"{what} must be in {lo} .. {hi}, got {value}")
    return int(value)


def _floats(value, n: int, what: str) -> list[float]:
    """``value`` as n finite Python floats (plain floats keep the per-sample cost at a few µs)."""
    if isinstance(value, np.ndarray):
        if value.shape != (n,):
            raise InputShapeError(f"{what} must have shape ({n},), got {value.shape}")
        value = value.tolist()
    else:
        try:
            value = list(value)
        except TypeError:
            raise InputTypeError(f"{what} must be {n} numbers, got {type(value).__name__}") from None
        if len(value) != n:
            raise InputShapeError(f"{what} must have {n} elements, got {len(value)}")
    try:
        if any(isinstance(x, (str, bytes)) for x in value):
            raise TypeError
        v = [float(x) for x in value]
    except (TypeError, ValueError):
        raise InputTypeError(f"{what} must be {n} numbers, got {value!r}") from None
    if not all(map(math.isfinite, v)):
        raise NonFiniteError(f"{what} must be finite, got {v}")
    return v


def _readonly(values: list[float]) -> np.ndarray:
    a = np.array(values, dtype=np.float64)
    a.setflags(write=False)
    return a


def _vector(value, n: int, what: str) -> np.ndarray:
    return _readonly(_floats(value, n, what))


def sensor_name(name) -> str:
    """``name`` checked against the wire's rule: 1 to 16 ASCII characters from [A-Za-z0-9_.-]."""
    if not isinstance(name, str):
        raise InputTypeError(f"sensor name must be a str, got {type(name).__name__}")
    if not _NAME_RE.fullmatch(name.encode("ascii", "replace")):
        raise ImuStreamError(f"sensor name {name!r} must be 1 to 16 characters from A-Z a-z 0-9 _ . -")
    return name


def canonical_quat_wxyz(quat_wxyz, norm_tol: float = NORM_TOL) -> np.ndarray:
    """A unit quaternion (w, x, y, z) with w >= 0, from one whose norm is 1 within ``norm_tol``.

    A quaternion already unit to float64 rounding is not re-divided (that would only shuffle its
    last bits), so the result equals the input bit for bit when the input has w >= 0.

    Returns
    -------
    ndarray, shape (4,)
        Read-only float64 (w, x, y, z).

    Raises
    ------
    InputShapeError, NonFiniteError
        Not 4 finite numbers.
    ImuStreamError
        The norm differs from 1 by more than ``norm_tol`` (a zero quaternion included).
    """
    return _readonly(_canonical(_floats(quat_wxyz, 4, "quaternion (w, x, y, z)"), norm_tol))


def _canonical(q: list[float], norm_tol: float) -> list[float]:
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    if abs(math.sqrt(n2) - 1.0) > norm_tol:
        raise ImuStreamError(
            f"quaternion (w, x, y, z) = {q} has norm {math.sqrt(n2):.6g}; "
            f"a unit quaternion (norm 1 within {norm_tol:g}) is required"
        )
    if abs(n2 - 1.0) > _UNIT_EXACT:
        n = math.sqrt(n2)
        q = [w / n, x / n, y / n, z / n]
    if q[0] < 0.0:
        q = [-v for v in q]  # q and -q are the same rotation: one hemisphere, so consumers may average and filter
    return q


@dataclass(frozen=True, eq=False)
class ImuSample:
    """One orientation sample of one sensor, validated.

    Construction checks every field and canonicalises the quaternion (unit, w >= 0).

    Attributes
    ----------
    sensor_id : int
        0 .. 65535 (the thesis IMUs: :data:`THESIS_SENSOR_IDS`).
    name : str
        1 to 16 characters from [A-Za-z0-9_.-] (e.g. ``"upper_arm_left"``).
    sequence : int
        Per-sensor sample counter, 0 .. 2**32 - 1 (wraps).
    sensor_time : float
        Sample time on the sensor's clock [s] (simulation time on the twin).
    quat_wxyz : ndarray, shape (4,)
        Orientation of the sensor frame in ``frame``, (w, x, y, z), unit, w >= 0, read-only.
    frame : Frame
        Reference frame of ``quat_wxyz``.
    acc : ndarray, shape (3,), or None
        Specific force (acceleration minus gravity) in the sensor frame [m/s^2]; at rest with
        sensor z up it reads about (0, 0, +9.81).
    gyro : ndarray, shape (3,), or None
        Angular velocity of the sensor in the sensor frame [rad/s].
    """

    sensor_id: int
    name: str
    sequence: int
    sensor_time: float
    quat_wxyz: np.ndarray
    frame: Frame = Frame.SENSOR_REFERENCE
    acc: np.ndarray | None = None
    gyro: np.ndarray | None = None

    def __post_init__(self) -> None:
        put = object.__setattr__  # frozen: the validated values replace the given ones once, here
        put(self, "sensor_id", _int_in(self.sensor_id, 0, 0xFFFF, "sensor id"))
        put(self, "name", sensor_name(self.name))
        put(self, "sequence", _int_in(self.sequence, 0, SEQUENCE_MODULUS - 1, "sequence number"))
        put(self, "sensor_time", finite_scalar(self.sensor_time, "sensor time"))
        put(self, "quat_wxyz", canonical_quat_wxyz(self.quat_wxyz))
        put(self, "frame", _frame(self.frame))
        if self.acc is not None:
            put(self, "acc", _vector(self.acc, 3, "accelerometer (ax, ay, az)"))
        if self.gyro is not None:
            put(self, "gyro", _vector(self.gyro, 3, "gyro (gx, gy, gz)"))

    @classmethod
    def _trusted(
        cls,
        sensor_id: int,
        name: str,
        sequence: int,
        sensor_time: float,
        quat_wxyz: np.ndarray,
        frame: Frame,
        acc: np.ndarray | None,
        gyro: np.ndarray | None,
    ) -> ImuSample:
        """A sample from fields the decoder has already checked (skips the second validation)."""
        self = object.__new__(cls)
        for key, value in (
            ("sensor_id", sensor_id),
            ("name", name),
            ("sequence", sequence),
            ("sensor_time", sensor_time),
            ("quat_wxyz", quat_wxyz),
            ("frame", frame),
            ("acc", acc),
            ("gyro", gyro),
        ):
            object.__setattr__(self, key, value)
        return self

    @property
    def flags(self) -> int:
        """Wire flags: which optional channels the sample carries."""
        return (FLAG_ACC if self.acc is not None else 0) | (FLAG_GYRO if self.gyro is not None else 0)

    @property
    def size(self) -> int:
        """Bytes of this sample's record on the wire."""
        return record_size(self.flags)

    def __repr__(self) -> str:
        q = ", ".join(f"{v:+.6f}" for v in self.quat_wxyz)
        extra = "".join(
            f", {k}={getattr(self, k).round(4).tolist()}" for k in ("acc", "gyro") if getattr(self, k) is not None
        )
        return (
            f"ImuSample({self.name!r}, id={self.sensor_id}, seq={self.sequence}, t={self.sensor_time:.6f} s, "
            f"quat_wxyz=({q}), frame={self.frame.name}{extra})"
        )


@dataclass(frozen=True, eq=False)
class ImuDatagram:
    """A decoded datagram: header fields and its samples (one, or several of one instant).

    Attributes
    ----------
    session : int
        The sender instance's random id (uint32).
    send_time : float
        When the sender packed the datagram, its UNIX clock [s].
    samples : tuple of ImuSample
    """

    session: int
    send_time: float
    samples: tuple[ImuSample, ...]


def record_size(flags: int) -> int:
    """Bytes of a record with these flags (64, 88 or 112)."""
    return RECORD_SIZE + VEC3.size * (bool(flags & FLAG_ACC) + bool(flags & FLAG_GYRO))


def encode_datagram(samples: Iterable[ImuSample], *, session: int = 0, send_time: float | None = None) -> bytes:
    """Pack samples of distinct sensors (usually one, or all sensors of one instant) into one datagram.

    Parameters
    ----------
    samples : iterable of ImuSample
    session : int
        The sender's id, uint32.
    send_time : float, optional
        UNIX time [s] to stamp; default ``time.time()`` now.

    Raises
    ------
    ImuStreamError
        No samples, two of the same sensor, or more than fit :data:`MAX_DATAGRAM_SIZE`.
    InputTypeError
        An element is not an :class:`ImuSample`.
    """
    samples = tuple(samples)
    if not samples:
        raise ImuStreamError("a datagram needs at least one sample")
    for s in samples:
        if not isinstance(s, ImuSample):
            raise InputTypeError(f"samples must be ImuSample objects, got {type(s).__name__}")
    _one_per_sensor(samples)
    size = HEADER_SIZE + sum(s.size for s in samples)
    if size > MAX_DATAGRAM_SIZE or len(samples) > 255:
        raise ImuStreamError(
            f"{len(samples)} samples need {size} bytes, more than the {MAX_DATAGRAM_SIZE}-byte "
            "datagram limit (an unfragmented UDP payload); send them in several datagrams"
        )
    session = _int_in(session, 0, 0xFFFFFFFF, "session")
    stamp = finite_scalar(time.time() if send_time is None else send_time, "send time")
    out = bytearray(size)
    HEADER.pack_into(out, 0, MAGIC, VERSION, len(samples), 0, session, stamp)
    off = HEADER_SIZE
    for s in samples:
        RECORD.pack_into(
            out,
            off,
            s.sensor_id,
            s.flags,
            int(s.frame),
            s.sequence,
            s.name.encode("ascii"),
            s.sensor_time,
            *s.quat_wxyz.tolist(),
        )
        off += RECORD_SIZE
        for v in (s.acc, s.gyro):
            if v is not None:
                VEC3.pack_into(out, off, *v.tolist())
                off += VEC3.size
    return bytes(out)


def encode_sample(sample: ImuSample, *, session: int = 0, send_time: float | None = None) -> bytes:
    """One sample as one datagram (see :func:`encode_datagram`)."""
    return encode_datagram((sample,), session=session, send_time=send_time)


def decode_datagram(data, norm_tol: float = NORM_TOL) -> ImuDatagram:
    """Parse and validate one datagram.

    Checks the magic, version, reserved bits, record count and the exact size, then every field:
    finite times and channels, a known frame tag and flags, a valid name, a quaternion of norm 1
    within ``norm_tol`` (returned normalised with w >= 0). Never returns NaN.

    Parameters
    ----------
    data : bytes-like
    norm_tol : float
        Allowed | |q| - 1 | of the quaternions.

    Raises
    ------
    ImuStreamError
        Whatever is wrong, named in the message (all problems of the bytes raise this type).
    InputTypeError
        ``data`` is not bytes-like.
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise InputTypeError(f"datagram must be bytes, got {type(data).__name__}")
    data = bytes(data)
    n = len(data)
    if n < HEADER_SIZE:
        raise ImuStreamError(f"datagram of {n} bytes is shorter than the {HEADER_SIZE}-byte header")
    magic, version, count, reserved, session, send_time = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ImuStreamError(f"bad magic {magic!r}, expected {MAGIC!r}: not a safecobot IMU datagram")
    if version != VERSION:
        raise ImuStreamError(f"unsupported version {version}; this decoder reads version {VERSION}")
    if reserved != 0:
        raise ImuStreamError(f"reserved header field is {reserved:#06x}, must be 0 in version {VERSION}")
    if n > MAX_DATAGRAM_SIZE:
        raise ImuStreamError(f"datagram of {n} bytes exceeds the {MAX_DATAGRAM_SIZE}-byte limit")
    if count == 0:
        raise ImuStreamError("datagram holds 0 records; at least 1 is required")
    if not math.isfinite(send_time):
        raise ImuStreamError(f"send time is {send_time}, must be finite")
    samples, off = [], HEADER_SIZE
    for i in range(count):
        sample, off = _decode_record(data, off, i, count, norm_tol)
        samples.append(sample)
    if off != n:
        raise ImuStreamError(
            f"datagram is {n} bytes but its {count} record(s) end at byte {off}: {n - off} trailing bytes"
        )
    _one_per_sensor(samples)
    return ImuDatagram(session=session, send_time=send_time, samples=tuple(samples))


def _one_per_sensor(samples: Sequence[ImuSample]) -> None:
    """A datagram holds one instant: one sample per sensor, so ids and names are each distinct."""
    ids, names = [s.sensor_id for s in samples], [s.name for s in samples]
    if len(set(ids)) != len(ids) or len(set(names)) != len(names):
        raise ImuStreamError(f"a datagram holds one sample per sensor; sensor ids {ids} / names {names} repeat")


def _decode_record(data: bytes, off: int, i: int, count: int, norm_tol: float) -> tuple[ImuSample, int]:
    """Record ``i`` starting at byte ``off``: the sample and the offset after it."""
    where = f"record {i + 1} of {count} (byte {off})"
    if len(data) - off < RECORD_SIZE:
        raise ImuStreamError(f"{where} is cut short: {len(data) - off} of at least {RECORD_SIZE} bytes")
    sid, flags, frame, seq, raw_name, t, w, x, y, z = RECORD.unpack_from(data, off)
    if flags & ~_KNOWN_FLAGS:
        raise ImuStreamError(f"{where}: unknown flag bits {flags & ~_KNOWN_FLAGS:#04x} (known: 0x01 acc, 0x02 gyro)")
    size = record_size(flags)
    if len(data) - off < size:
        raise ImuStreamError(f"{where} is cut short: {len(data) - off} of {size} bytes (flags {flags:#04x})")
    name = _decode_name(raw_name, where)
    pos = off + RECORD_SIZE
    channels: list[np.ndarray | None] = []
    for flag, label in ((FLAG_ACC, "accelerometer (ax, ay, az)"), (FLAG_GYRO, "gyro (gx, gy, gz)")):
        if flags & flag:
            v = VEC3.unpack_from(data, pos)
            pos += VEC3.size
            if not all(map(math.isfinite, v)):
                raise ImuStreamError(f"{where} (sensor {name!r}): {label} is {list(v)}, must be finite")
            channels.append(_readonly(list(v)))
        else:
            channels.append(None)
    if not math.isfinite(t):
        raise ImuStreamError(f"{where} (sensor {name!r}): sensor time is {t}, must be finite")
    q = [w, x, y, z]
    if not all(map(math.isfinite, q)):
        raise ImuStreamError(f"{where} (sensor {name!r}): quaternion (w, x, y, z) = {q} is not finite")
    try:
        q = _canonical(q, norm_tol)
    except ImuStreamError as exc:
        raise ImuStreamError(f"{where} (sensor {name!r}): {exc}") from None
    sample = ImuSample._trusted(sid, name, seq, t, _readonly(q), _frame(frame, where=where), *channels)
    return sample, off + size


def _decode_name(raw: bytes, where: str) -> str:
    text, _, pad = raw.partition(b"\0")
    if pad.strip(b"\0"):
        raise ImuStreamError(f"{where}: sensor name field {raw!r} has bytes after its NUL terminator")
    if not _NAME_RE.fullmatch(text):
        raise ImuStreamError(f"{where}: sensor name {text!r} must be 1 to 16 characters from A-Z a-z 0-9 _ . -")
    return text.decode("ascii")


def samples_of(
    names: Sequence[str],
    quat_wxyz,
    sensor_time,
    sequences: Sequence[int],
    sensor_ids: Sequence[int],
    *,
    frame: Frame = Frame.SENSOR_REFERENCE,
    acc=None,
    gyro=None,
) -> list[ImuSample]:
    """Samples of k sensors from arrays: ``quat_wxyz`` (k, 4) (w, x, y, z), ``sensor_time`` [s] scalar
    or (k,), optional ``acc`` / ``gyro`` (k, 3) [m/s^2] / [rad/s]."""
    k = len(names)
    q = np.asarray(quat_wxyz, dtype=np.float64)
    if q.shape != (k, 4):
        raise InputShapeError(f"quat_wxyz must have shape ({k}, 4) for {k} sensors, got {q.shape}")
    t = (
        np.broadcast_to(np.asarray(sensor_time, dtype=np.float64), (k,))
        if np.ndim(sensor_time) == 0
        else np.asarray(sensor_time, dtype=np.float64)
    )
    if t.shape != (k,):
        raise InputShapeError(f"sensor_time must be a number or have shape ({k},), got {t.shape}")
    extra = {}
    for key, v in (("acc", acc), ("gyro", gyro)):
        if v is not None:
            v = np.asarray(v, dtype=np.float64)
            if v.shape != (k, 3):
                raise InputShapeError(f"{key} must have shape ({k}, 3), got {v.shape}")
            extra[key] = v
    return [
        ImuSample(sensor_ids[i], names[i], sequences[i], t[i], q[i], frame, **{key: v[i] for key, v in extra.items()})
        for i in range(k)
    ]
