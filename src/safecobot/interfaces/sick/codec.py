"""Reading and writing the parameter values of a SOPAS telegram in CoLa A and CoLa B.

One reader and one writer per dialect, with the same methods, so that every telegram layout
(the scan telegram, command parameters, replies) is written once for both dialects.

* **CoLa A** values are space-separated ASCII tokens. A token without a sign is **hex**
  (``5DC``); a token starting with ``+``/``-`` is **decimal** (``+500``). A signed field written
  in hex is the two's complement of the field width (``FFF92230`` = -450000 as int32). A float32
  is the hex of its IEEE-754 bits (``3F800000`` = 1.0). A string is its length (a uint16 token)
  followed by that many characters, which may contain spaces.
* **CoLa B** values are big-endian binary: uint8/16/32, int8/16/32, float32; a string is a uint16
  length followed by its bytes.

Readers raise :class:`~safecobot.errors.TelegramError` naming the field that was missing,
truncated, malformed or out of range; no ``IndexError`` or ``struct.error`` escapes.
"""

from __future__ import annotations

import builtins  # annotations write builtins.int where a class has a method named int
import math
import re
import struct

import numpy as np

from ...errors import InputTypeError, TelegramError
from .framing import Dialect

_HEX = re.compile(rb"[0-9A-Fa-f]{1,16}\Z")
_DEC = re.compile(rb"[+-][0-9]{1,20}\Z")
_FLOAT_DEC = re.compile(rb"[+-][0-9]+(\.[0-9]*)?([eE][+-]?[0-9]+)?\Z")
_HEX_RUN = {b: re.compile(rb"(?:[0-9A-Fa-f]{1,%d} )*[0-9A-Fa-f]{1,%d}" % (b // 4, b // 4)) for b in (8, 16, 32)}
_UNPACK = {(8, False): ">B", (16, False): ">H", (32, False): ">I", (8, True): ">b", (16, True): ">h", (32, True): ">i"}
_BITS = (8, 16, 32)


def _check_bits(bits: int) -> None:
    if bits not in _BITS:
        raise InputTypeError(f"bits must be 8, 16 or 32, got {bits!r}")


def _limits(bits: int, signed: bool) -> tuple[int, int]:
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)


class TokenReader:
    """Cursor over the parameters of a CoLa A telegram.

    Parameters
    ----------
    body : bytes
        The parameter text (after the command type and name and their separating space).
    context : str
        Names the telegram in error messages (e.g. ``"LMDscandata"``).
    """

    dialect = Dialect.COLA_A

    def __init__(self, body: bytes, context: str = "telegram") -> None:
        self._s = bytes(body)
        self._pos = 0
        self.context = context

    def _fail(self, field: str, what: str, reason: str) -> TelegramError:
        return TelegramError(
            f"{self.context}: field '{field}' {what} (CoLa A, at character {self._pos})", field, reason
        )

    def at_end(self) -> bool:
        """True when every parameter has been read."""
        return self._pos >= len(self._s)

    def remaining(self) -> int:
        """Characters not read yet."""
        return max(0, len(self._s) - self._pos)

    def expect_end(self) -> None:
        """Raise if parameters are left over (a wrong count earlier in the telegram)."""
        if not self.at_end():
            rest = self._s[self._pos : self._pos + 24]
            raise TelegramError(
                f"{self.context}: {self.remaining()} unexpected characters after the last field "
                f"(starting {rest!r}); a count earlier in the telegram is wrong",
                "end",
                "trailing",
            )

    def token(self, field: str) -> bytes:
        """The next space-separated token."""
        s, pos = self._s, self._pos
        if pos >= len(s):
            raise self._fail(field, "is missing: the telegram ends before it", "truncated")
        end = s.find(b" ", pos)
        end = len(s) if end < 0 else end
        tok = s[pos:end]
        if not tok:
            raise self._fail(field, "is empty (two spaces in a row)", "syntax")
        self._pos = end + 1
        return tok

    def _int(self, tok: bytes, bits: int, signed: bool, field: str) -> int:
        lo, hi = _limits(bits, signed)
        if _DEC.match(tok):
            value = int(tok)
        elif _HEX.match(tok):
            value = int(tok, 16)
            if value > (1 << bits) - 1:
                raise self._fail(field, f"= {tok.decode()} (hex) does not fit {bits} bits", "range")
            if signed and value > hi:  # hex of a signed field is its two's complement
                value -= 1 << bits
        else:
            raise self._fail(
                field, f"= {tok[:24]!r} is not a number (hex digits, or decimal with a +/- sign)", "syntax"
            )
        if not lo <= value <= hi:
            kind = "int" if signed else "uint"
            raise self._fail(field, f"= {value} is outside the {kind}{bits} range {lo}..{hi}", "range")
        return value

    def uint(self, bits: int, field: str) -> int:
        """An unsigned integer of ``bits`` (8, 16, 32) bits."""
        _check_bits(bits)
        return self._int(self.token(field), bits, False, field)

    def int(self, bits: int, field: str) -> int:
        """A signed integer of ``bits`` bits (hex tokens are two's complement)."""
        _check_bits(bits)
        return self._int(self.token(field), bits, True, field)

    def float32(self, field: str) -> float:
        """A float32: 8 hex digits of its IEEE bits, or a signed decimal; must be finite."""
        tok = self.token(field)
        if _HEX.match(tok) and len(tok) <= 8:
            value = struct.unpack(">f", int(tok, 16).to_bytes(4, "big"))[0]
        elif _FLOAT_DEC.match(tok):
            value = float(tok)
        else:
            raise self._fail(
                field, f"= {tok[:24]!r} is not a float32 (8 hex digits of its bits, or signed decimal)", "syntax"
            )
        if not math.isfinite(value):
            raise self._fail(field, f"= {tok.decode()} is not a finite number", "range")
        return float(value)

    def chars(self, n: builtins.int, field: str) -> bytes:
        """Exactly ``n`` raw characters (spaces included), then a separator or the end."""
        s, pos = self._s, self._pos
        if n == 0:
            return b""
        if pos + n > len(s):
            raise self._fail(field, f"needs {n} characters, only {max(0, len(s) - pos)} are left", "truncated")
        out = s[pos : pos + n]
        nxt = pos + n
        if nxt < len(s) and s[nxt : nxt + 1] != b" ":
            raise self._fail(field, f"is longer than its length field says ({n} characters)", "syntax")
        self._pos = nxt + 1
        return out

    def string(self, field: str, max_len: builtins.int = 0xFFFF) -> str:
        """A length-prefixed string (uint16 length token, then the characters)."""
        n = self.uint(16, f"{field} length")
        if n > max_len:
            raise self._fail(field, f"length {n} exceeds the allowed {max_len}", "range")
        return _ascii(self.chars(n, field), self, field)

    def fixed(self, n: builtins.int, field: str) -> str:
        """A fixed-length string such as ``DIST1`` (one token of exactly ``n`` characters)."""
        tok = self.token(field)
        if len(tok) != n:
            raise self._fail(field, f"= {tok[:24]!r} must be {n} characters", "syntax")
        return _ascii(tok, self, field)

    def uint_array(self, n: builtins.int, bits: builtins.int, field: str) -> np.ndarray:
        """``n`` unsigned integers as an int64 array (n,)."""
        _check_bits(bits)
        if n == 0:
            return np.zeros(0, dtype=np.int64)
        # Fast path: n plain hex tokens of at most bits/4 digits, checked with one regular expression.
        parts = self._s[self._pos :].split(b" ", n)
        chunk = b" ".join(parts[:n])
        if len(parts) >= n and _HEX_RUN[bits].fullmatch(chunk):
            self._pos += len(chunk) + 1
            return np.array([int(t, 16) for t in parts[:n]], dtype=np.int64)
        out = np.empty(n, dtype=np.int64)  # slow path: decimal tokens, or an error to locate
        for i in range(n):
            out[i] = self._int(self.token(f"{field} [{i}]"), bits, False, f"{field} [{i}]")
        return out


class BinaryReader:
    """Cursor over the parameters of a CoLa B telegram (big-endian).

    Parameters
    ----------
    body : bytes
        Parameter bytes (after the command type, name and separating space).
    context : str
        Names the telegram in error messages.
    offset : int
        Position of ``body[0]`` in the whole frame, so messages give frame offsets (the spec's
        CoLa B offsets count from the first 0x02).
    """

    dialect = Dialect.COLA_B

    def __init__(self, body: bytes, context: str = "telegram", offset: int = 0) -> None:
        self._b = bytes(body)
        self._pos = 0
        self.context = context
        self.offset = offset

    def _fail(self, field: str, what: str, reason: str) -> TelegramError:
        return TelegramError(
            f"{self.context}: field '{field}' {what} (CoLa B, at byte {self.offset + self._pos})", field, reason
        )

    def at_end(self) -> bool:
        return self._pos >= len(self._b)

    def remaining(self) -> int:
        return max(0, len(self._b) - self._pos)

    def expect_end(self) -> None:
        if not self.at_end():
            raise TelegramError(
                f"{self.context}: {self.remaining()} unexpected bytes after the last field "
                f"(at byte {self.offset + self._pos}); a count earlier in the telegram is wrong",
                "end",
                "trailing",
            )

    def _take(self, n: int, field: str) -> bytes:
        if self._pos + n > len(self._b):
            raise self._fail(
                field, f"needs {n} bytes, only {self.remaining()} are left (telegram cut short)", "truncated"
            )
        out = self._b[self._pos : self._pos + n]
        self._pos += n
        return out

    def uint(self, bits: int, field: str) -> int:
        _check_bits(bits)
        return struct.unpack(_UNPACK[bits, False], self._take(bits // 8, field))[0]

    def int(self, bits: int, field: str) -> int:
        _check_bits(bits)
        return struct.unpack(_UNPACK[bits, True], self._take(bits // 8, field))[0]

    def float32(self, field: str) -> float:
        value = struct.unpack(">f", self._take(4, field))[0]
        if not math.isfinite(value):
            self._pos -= 4
            raise self._fail(field, f"= {value} is not a finite number", "range")
        return float(value)

    def chars(self, n: builtins.int, field: str) -> bytes:
        return self._take(n, field)

    def string(self, field: str, max_len: builtins.int = 0xFFFF) -> str:
        n = self.uint(16, f"{field} length")
        if n > max_len:
            raise self._fail(field, f"length {n} exceeds the allowed {max_len}", "range")
        return _ascii(self._take(n, field), self, field)

    def fixed(self, n: builtins.int, field: str) -> str:
        return _ascii(self._take(n, field), self, field)

    def uint_array(self, n: builtins.int, bits: builtins.int, field: str) -> np.ndarray:
        _check_bits(bits)
        raw = self._take(n * bits // 8, f"{field} ({n} values)")
        return np.frombuffer(raw, dtype=f">u{bits // 8}").astype(np.int64)


def _ascii(raw: bytes, reader, field: str) -> str:
    if any(not 0x20 <= b <= 0x7E for b in raw):
        raise reader._fail(field, f"= {raw[:24]!r} holds non-printable bytes (printable ASCII only)", "syntax")
    return raw.decode("ascii")


class TokenWriter:
    """Builds the parameter text of a CoLa A telegram (the device's style: upper-case hex)."""

    dialect = Dialect.COLA_A

    def __init__(self) -> None:
        self._parts: list[bytes] = []

    def uint(self, value: int, bits: int, field: str = "value") -> TokenWriter:
        self._parts.append(b"%X" % _check_int(value, bits, False, field))
        return self

    def int(self, value: int, bits: int, field: str = "value", decimal: bool = False) -> TokenWriter:
        """A signed integer: two's-complement hex (the device's style) or, with ``decimal``, ``+n``/``-n``."""
        v = _check_int(value, bits, True, field)
        self._parts.append(b"%+d" % v if decimal else b"%X" % (v & ((1 << bits) - 1)))
        return self

    def float32(self, value: float, field: str = "value") -> TokenWriter:
        self._parts.append(b"%08X" % int.from_bytes(_pack_float(value, field), "big"))
        return self

    def chars(self, raw: bytes, field: str = "value") -> TokenWriter:
        if raw:
            self._parts.append(bytes(raw))
        return self

    def string(self, text: str, field: str = "value") -> TokenWriter:
        raw = _encode_text(text, field)
        self.uint(len(raw), 16, f"{field} length")
        return self.chars(raw, field)

    def fixed(self, text: str, n: builtins.int, field: str = "value") -> TokenWriter:
        raw = _encode_text(text, field)
        if len(raw) != n or b" " in raw:
            raise TelegramError(f"{field} = {text!r} must be {n} characters without spaces", field)
        return self.chars(raw, field)

    def uint_array(self, values, bits: builtins.int, field: str = "values") -> TokenWriter:
        arr = _check_array(values, bits, field)
        if arr.size:
            self._parts.append(" ".join(map("{:X}".format, arr.tolist())).encode("ascii"))
        return self

    def payload(self) -> bytes:
        """The parameters joined by single spaces."""
        return b" ".join(self._parts)


class BinaryWriter:
    """Builds the parameter bytes of a CoLa B telegram (big-endian)."""

    dialect = Dialect.COLA_B

    def __init__(self) -> None:
        self._buf = bytearray()

    def uint(self, value: int, bits: int, field: str = "value") -> BinaryWriter:
        v = _check_int(value, bits, False, field)
        self._buf += struct.pack(_UNPACK[bits, False], v)
        return self

    def int(self, value: int, bits: int, field: str = "value", decimal: bool = False) -> BinaryWriter:
        v = _check_int(value, bits, True, field)
        self._buf += struct.pack(_UNPACK[bits, True], v)
        return self

    def float32(self, value: float, field: str = "value") -> BinaryWriter:
        self._buf += _pack_float(value, field)
        return self

    def chars(self, raw: bytes, field: str = "value") -> BinaryWriter:
        self._buf += bytes(raw)
        return self

    def string(self, text: str, field: str = "value") -> BinaryWriter:
        raw = _encode_text(text, field)
        self.uint(len(raw), 16, f"{field} length")
        return self.chars(raw, field)

    def fixed(self, text: str, n: builtins.int, field: str = "value") -> BinaryWriter:
        raw = _encode_text(text, field)
        if len(raw) != n:
            raise TelegramError(f"{field} = {text!r} must be {n} characters", field)
        return self.chars(raw, field)

    def uint_array(self, values, bits: builtins.int, field: str = "values") -> BinaryWriter:
        arr = _check_array(values, bits, field)
        self._buf += arr.astype(f">u{bits // 8}").tobytes()
        return self

    def payload(self) -> bytes:
        return bytes(self._buf)


def _check_int(value, bits: int, signed: bool, field: str) -> int:
    _check_bits(bits)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputTypeError(f"{field} must be an int, got {type(value).__name__}")
    lo, hi = _limits(bits, signed)
    if not lo <= int(value) <= hi:
        kind = "int" if signed else "uint"
        raise TelegramError(f"{field} = {int(value)} is outside the {kind}{bits} range {lo}..{hi}", field, "range")
    return int(value)


def _pack_float(value: float, field: str) -> bytes:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise TelegramError(f"{field} = {v} is not finite; a telegram holds finite numbers only", field)
    try:
        return struct.pack(">f", v)
    except OverflowError:
        raise TelegramError(f"{field} = {v} does not fit a float32", field) from None


def _encode_text(text: str, field: str) -> bytes:
    if not isinstance(text, str):
        raise InputTypeError(f"{field} must be a str, got {type(text).__name__}")
    raw = text.encode("ascii", errors="replace")
    if not text.isascii() or any(not 0x20 <= b <= 0x7E for b in raw):
        raise TelegramError(f"{field} = {text!r} must be printable ASCII", field)
    if len(raw) > 0xFFFF:
        raise TelegramError(f"{field} has {len(raw)} characters; a SOPAS string holds at most 65535", field)
    return raw


def _check_array(values, bits: int, field: str) -> np.ndarray:
    _check_bits(bits)
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise TelegramError(f"{field} must be a 1-D array, got shape {arr.shape}", field)
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise InputTypeError(f"{field} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    if arr.size and (arr.min() < 0 or arr.max() > (1 << bits) - 1):
        raise TelegramError(
            f"{field} holds values outside the uint{bits} range 0..{(1 << bits) - 1} "
            f"(min {arr.min()}, max {arr.max()})",
            field,
        )
    return arr


def reader_for(dialect: Dialect, body: bytes, context: str = "telegram", offset: int = 0):
    """A :class:`TokenReader` or :class:`BinaryReader` over ``body``."""
    if dialect is Dialect.COLA_A:
        return TokenReader(body, context)
    return BinaryReader(body, context, offset)


def writer_for(dialect: Dialect):
    """A fresh :class:`TokenWriter` or :class:`BinaryWriter`."""
    return TokenWriter() if dialect is Dialect.COLA_A else BinaryWriter()


__all__ = ["TokenReader", "BinaryReader", "TokenWriter", "BinaryWriter", "reader_for", "writer_for"]
