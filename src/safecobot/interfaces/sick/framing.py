"""CoLa framing of SICK SOPAS telegrams on a TCP byte stream (CoLa A and CoLa B).

* **CoLa A** (ASCII): ``STX (0x02)`` + payload + ``ETX (0x03)``. The payload is printable ASCII;
  it never contains STX or ETX.
* **CoLa B** (binary): ``02 02 02 02`` + payload length (uint32, big-endian, payload only) +
  payload + one checksum byte, the XOR of all payload bytes.

:class:`FrameSplitter` cuts a byte stream into frames of either dialect as bytes arrive: it keeps
partial frames until they are complete, skips garbage between frames, and rejects frames longer
than its limit (then resynchronises on the next frame start). See docs/sick-tim.md.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from functools import reduce

from ...errors import FramingError, InputTypeError

STX = 0x02
ETX = 0x03
#: Start of a CoLa B frame.
COLA_B_MAGIC = b"\x02\x02\x02\x02"
#: CoLa B framing overhead: 4 magic bytes, 4 length bytes, 1 checksum byte.
COLA_B_OVERHEAD = 9
#: Default largest frame (whole frame, framing included) a splitter accepts [bytes]. An 811-beam
#: CoLa A telegram with 16-bit RSSI, name and time is about 9 kB; uos/sick_tim reads into 64 KiB.
DEFAULT_MAX_FRAME = 65536


class Dialect(enum.Enum):
    """The two CoLa dialects: ``COLA_A`` (ASCII) and ``COLA_B`` (binary)."""

    COLA_A = "A"
    COLA_B = "B"


@dataclass(frozen=True)
class Frame:
    """One complete, checked frame.

    Attributes
    ----------
    dialect : Dialect
    payload : bytes
        The telegram without framing (no STX/ETX, no header, no checksum).
    """

    dialect: Dialect
    payload: bytes


def checksum(payload: bytes) -> int:
    """CoLa B checksum: the XOR of all payload bytes (0..255)."""
    return reduce(lambda a, b: a ^ b, payload, 0)


def _as_bytes(data, what: str) -> bytes:
    if isinstance(data, str):
        try:
            return data.encode("ascii")
        except UnicodeEncodeError:
            raise FramingError(f"{what} must be ASCII text, got non-ASCII characters in {data[:40]!r}") from None
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise InputTypeError(f"{what} must be bytes (or str for CoLa A), got {type(data).__name__}")
    return bytes(data)


def frame_cola_a(payload) -> bytes:
    """Wrap a CoLa A payload (bytes or ASCII str) in STX ... ETX.

    Raises
    ------
    FramingError
        If the payload holds STX, ETX or bytes outside printable ASCII (0x20..0x7E), which a
        CoLa A receiver could not delimit.
    """
    data = _as_bytes(payload, "CoLa A payload")
    bad = next((i for i, b in enumerate(data) if not 0x20 <= b <= 0x7E), None)
    if bad is not None:
        raise FramingError(
            f"CoLa A payload byte {bad} is 0x{data[bad]:02X}; only printable ASCII "
            "0x20..0x7E is allowed (binary data needs CoLa B)"
        )
    return bytes((STX,)) + data + bytes((ETX,))


def frame_cola_b(payload) -> bytes:
    """Wrap a CoLa B payload: magic, uint32 big-endian length, payload, XOR checksum."""
    data = _as_bytes(payload, "CoLa B payload")
    if len(data) > 0xFFFFFFFF:
        raise FramingError(f"CoLa B payload of {len(data)} bytes does not fit the uint32 length field")
    return COLA_B_MAGIC + struct.pack(">I", len(data)) + data + bytes((checksum(data),))


def encode_frame(payload, dialect: Dialect) -> bytes:
    """Frame ``payload`` in ``dialect`` (:func:`frame_cola_a` or :func:`frame_cola_b`)."""
    if dialect is Dialect.COLA_A:
        return frame_cola_a(payload)
    if dialect is Dialect.COLA_B:
        return frame_cola_b(payload)
    raise InputTypeError(f"dialect must be Dialect.COLA_A or Dialect.COLA_B, got {dialect!r}")


def decode_frame(frame) -> Frame:
    """Check and unwrap exactly one frame (nothing before or after it).

    Raises
    ------
    FramingError
        If ``frame`` is not one complete, well-formed frame of either dialect (says what was wrong).
    """
    data = _as_bytes(frame, "frame")
    if data.startswith(COLA_B_MAGIC):
        if len(data) < COLA_B_OVERHEAD:
            raise FramingError(
                f"CoLa B frame cut short: {len(data)} bytes, the framing alone needs {COLA_B_OVERHEAD}", "cut", "B"
            )
        (length,) = struct.unpack_from(">I", data, 4)
        if len(data) != length + COLA_B_OVERHEAD:
            raise FramingError(
                f"CoLa B length field says {length} payload bytes, so the frame must be "
                f"{length + COLA_B_OVERHEAD} bytes; got {len(data)}",
                "length",
                "B",
            )
        payload = data[8:-1]
        if checksum(payload) != data[-1]:
            raise FramingError(
                f"CoLa B checksum mismatch: frame says 0x{data[-1]:02X}, "
                f"XOR of the payload is 0x{checksum(payload):02X}",
                "checksum",
                "B",
            )
        return Frame(Dialect.COLA_B, payload)
    if data[:1] == bytes((STX,)):
        if len(data) < 2 or data[-1] != ETX:
            raise FramingError(
                "CoLa A frame must end with ETX (0x03); it is cut short or has trailing bytes", "cut", "A"
            )
        payload = data[1:-1]
        for i, b in enumerate(payload):
            if b in (STX, ETX):
                raise FramingError(
                    f"CoLa A frame holds 0x{b:02X} at payload byte {i}: one frame only, please", "length", "A"
                )
        return Frame(Dialect.COLA_A, payload)
    raise FramingError(
        f"a frame starts with 0x02 (CoLa A) or 02 02 02 02 (CoLa B); got {data[:8].hex(' ')!r}", "garbage"
    )


class FrameSplitter:
    """Incremental splitter of a TCP byte stream into CoLa A and CoLa B frames.

    Feed it whatever ``recv`` returned; it returns the frames completed so far and keeps the rest.

    Parameters
    ----------
    max_frame : int
        Largest frame accepted, framing included [bytes]. A CoLa B header announcing more, or a
        CoLa A frame running longer without ETX, is reported as a :class:`FramingError` and skipped.

    Notes
    -----
    Resynchronisation rules (the stream may carry garbage, e.g. a client that sends noise):

    * bytes before a 0x02 are garbage; they are dropped (reported once per run of garbage);
    * ``02 02 02 02`` starts a CoLa B frame; its length field decides where it ends. A bad
      checksum drops that one frame (the length was plausible, so the next frame follows it);
    * a lone 0x02 starts a CoLa A frame that ends at the next 0x03. A 0x02 before that 0x03
      means the frame was cut short: it is dropped and parsing restarts at the new 0x02;
    * an oversized CoLa A frame is dropped up to its ETX (or the next STX); an oversized CoLa B
      header is dropped and the splitter looks for the next 0x02.
    """

    def __init__(self, max_frame: int = DEFAULT_MAX_FRAME) -> None:
        if isinstance(max_frame, bool) or not isinstance(max_frame, int) or max_frame < 16:
            raise InputTypeError(f"max_frame must be an int >= 16 bytes, got {max_frame!r}")
        self.max_frame = max_frame
        self._buf = bytearray()
        self._skipping_oversized = False  # inside an oversized CoLa A frame: drop until ETX/STX

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the rest of a frame."""
        return len(self._buf)

    def clear(self) -> None:
        """Forget buffered bytes (e.g. after a reconnect)."""
        self._buf.clear()
        self._skipping_oversized = False

    def feed(self, data) -> list[Frame | FramingError]:
        """Add received bytes; return the frames they completed, in order.

        Returns
        -------
        list of Frame or FramingError
            Complete frames, and, in stream order, a :class:`FramingError` (not raised) for every
            rejected stretch of bytes, so the caller can log it and go on.
        """
        self._buf += _as_bytes(data, "stream data")
        out: list[Frame | FramingError] = []
        while self._step(out):
            pass
        return out

    # ------------------------------------------------------------------ internals
    def _step(self, out: list) -> bool:
        """Consume one frame or one stretch of garbage from the buffer; False when more bytes are needed."""
        buf = self._buf
        if not buf:
            return False
        if self._skipping_oversized:
            return self._skip_oversized_tail()
        start = buf.find(STX)
        if start < 0:
            out.append(
                FramingError(
                    f"{len(buf)} bytes of garbage outside any frame were dropped "
                    f"(starting {bytes(buf[:8]).hex(' ')!r})",
                    "garbage",
                )
            )
            buf.clear()
            return False
        if start > 0:
            out.append(
                FramingError(
                    f"{start} bytes of garbage before a frame start were dropped "
                    f"(starting {bytes(buf[:8]).hex(' ')!r})",
                    "garbage",
                )
            )
            del buf[:start]
        # buf[0] is STX: CoLa B if four of them, else CoLa A; wait while it could still be either.
        head = bytes(buf[:4])
        if COLA_B_MAGIC.startswith(head) and len(head) < 4:
            return False
        if head == COLA_B_MAGIC:
            return self._cola_b(out)
        return self._cola_a(out)

    def _cola_b(self, out: list) -> bool:
        buf = self._buf
        if len(buf) < 8:
            return False
        (length,) = struct.unpack_from(">I", buf, 4)
        total = length + COLA_B_OVERHEAD
        if total > self.max_frame:
            out.append(
                FramingError(
                    f"CoLa B frame announces {length} payload bytes ({total} with framing), "
                    f"above the limit of {self.max_frame} bytes; header dropped, resynchronising",
                    "oversized",
                    "B",
                )
            )
            del buf[:8]
            return True
        if len(buf) < total:
            return False
        payload = bytes(buf[8 : total - 1])
        crc = buf[total - 1]
        del buf[:total]
        if checksum(payload) != crc:
            out.append(
                FramingError(
                    f"CoLa B checksum mismatch: frame says 0x{crc:02X}, XOR of its "
                    f"{length} payload bytes is 0x{checksum(payload):02X}; frame dropped",
                    "checksum",
                    "B",
                )
            )
        else:
            out.append(Frame(Dialect.COLA_B, payload))
        return True

    def _cola_a(self, out: list) -> bool:
        buf = self._buf
        limit = min(len(buf), self.max_frame)
        etx = buf.find(ETX, 1, limit)
        stx = buf.find(STX, 1, etx if etx >= 0 else limit)
        if stx > 0:  # a new frame starts before this one ended: this one was cut short
            out.append(
                FramingError(
                    f"CoLa A frame cut short: a new STX came after {stx - 1} payload bytes without ETX; dropped",
                    "cut",
                    "A",
                )
            )
            del buf[:stx]
            return True
        if etx > 0:
            payload = bytes(buf[1:etx])
            del buf[: etx + 1]
            out.append(Frame(Dialect.COLA_A, payload))
            return True
        if len(buf) >= self.max_frame:
            out.append(
                FramingError(
                    f"CoLa A frame longer than the limit of {self.max_frame} bytes without ETX; dropped up to its ETX",
                    "oversized",
                    "A",
                )
            )
            del buf[: self.max_frame]  # later bytes may already hold its ETX and further frames
            self._skipping_oversized = True
            return True
        return False

    def _skip_oversized_tail(self) -> bool:
        buf = self._buf
        etx, stx = buf.find(ETX), buf.find(STX)
        ends = [i for i in (etx, stx) if i >= 0]
        if not ends:
            buf.clear()
            return False
        end = min(ends)
        del buf[: end + 1 if end == etx else end]  # ETX belongs to the dropped frame; STX starts the next
        self._skipping_oversized = False
        return True


__all__ = [
    "STX",
    "ETX",
    "COLA_B_MAGIC",
    "COLA_B_OVERHEAD",
    "DEFAULT_MAX_FRAME",
    "Dialect",
    "Frame",
    "checksum",
    "frame_cola_a",
    "frame_cola_b",
    "encode_frame",
    "decode_frame",
    "FrameSplitter",
]
