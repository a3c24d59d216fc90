"""SOPAS messages: command type + name + parameters, in either CoLa dialect.

A payload (the frame without its framing) starts with a three-letter command type and, after
one space, the variable, method or event name; parameters follow after one more space:

``sRN LMDscandata`` · ``sMN SetAccessMode 03 F4724744`` (CoLa A) · ``sMN SetAccessMode ␠\\x03\\xf4rGD``
(CoLa B: the type and name are ASCII, the parameters binary).

Exceptions to that pattern, both from the real devices' logs and drivers:

* ``sFA <code>``: the error reply carries no name. CoLa A writes the code as a hex token,
  CoLa B as a uint16 right after ``sFA`` (LD-MRS/LMS ``SopasBase`` reads it at byte 11 of the frame).
* reads by index: ``sRI0`` / ``sRI 0`` (CoLa A, uos/sick_tim sends ``sRI0``) and ``sRI`` + uint16
  (CoLa B); the reply is ``sRA 0 ...``.

Request types and their replies (SOPAS, docs/sick-tim.md): ``sRN→sRA``, ``sWN→sWA``,
``sMN→sAN`` (some devices ``sMA``), ``sEN→sEA`` then ``sSN`` events, ``sRI→sRA``; ``sFA`` is an error.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass

from ...errors import InputTypeError, ProtocolError
from .codec import reader_for
from .framing import Dialect, Frame

#: SOPAS error codes (the index is the code sent in ``sFA``), per ansarid/pysicktim and SICK's SopasBase.
SOPAS_ERRORS = (
    "Sopas_Ok",
    "Sopas_Error_METHODIN_ACCESSDENIED",
    "Sopas_Error_METHODIN_UNKNOWNINDEX",
    "Sopas_Error_VARIABLE_UNKNOWNINDEX",
    "Sopas_Error_LOCALCONDITIONFAILED",
    "Sopas_Error_INVALID_DATA",
    "Sopas_Error_UNKNOWN_ERROR",
    "Sopas_Error_BUFFER_OVERFLOW",
    "Sopas_Error_BUFFER_UNDERFLOW",
    "Sopas_Error_ERROR_UNKNOWN_TYPE",
    "Sopas_Error_VARIABLE_WRITE_ACCESSDENIED",
    "Sopas_Error_UNKNOWN_CMD_FOR_NAMESERVER",
    "Sopas_Error_UNKNOWN_COLA_COMMAND",
    "Sopas_Error_METHODIN_SERVER_BUSY",
    "Sopas_Error_FLEX_OUT_OF_BOUNDS",
    "Sopas_Error_EVENTREG_UNKNOWNINDEX",
    "Sopas_Error_COLA_A_VALUE_OVERFLOW",
    "Sopas_Error_COLA_A_INVALID_CHARACTER",
    "Sopas_Error_OSAI_NO_MESSAGE",
    "Sopas_Error_OSAI_NO_ANSWER_MESSAGE",
    "Sopas_Error_INTERNAL",
    "Sopas_Error_HubAddressCorrupted",
    "Sopas_Error_HubAddressDecoding",
    "Sopas_Error_HubAddressAddressExceeded",
    "Sopas_Error_HubAddressBlankExpected",
    "Sopas_Error_AsyncMethodsAreSuppressed",
    "Sopas_Error_ComplexArraysNotSupported",
)

# Codes used by name in this package.
METHODIN_ACCESSDENIED = 1
METHODIN_UNKNOWNINDEX = 2
VARIABLE_UNKNOWNINDEX = 3
LOCALCONDITIONFAILED = 4
BUFFER_OVERFLOW = 7
BUFFER_UNDERFLOW = 8
VARIABLE_WRITE_ACCESSDENIED = 10
UNKNOWN_COLA_COMMAND = 12
METHODIN_SERVER_BUSY = 13
EVENTREG_UNKNOWNINDEX = 15
COLA_A_VALUE_OVERFLOW = 16
COLA_A_INVALID_CHARACTER = 17
INTERNAL = 20

#: Request type -> the reply types that answer it.
REPLY_KINDS = {"sRN": ("sRA",), "sRI": ("sRA",), "sWN": ("sWA",), "sMN": ("sAN", "sMA"), "sEN": ("sEA",)}
REQUEST_KINDS = tuple(REPLY_KINDS)
KNOWN_KINDS = REQUEST_KINDS + ("sRA", "sWA", "sAN", "sMA", "sEA", "sSN", "sFA")

_KIND = re.compile(rb"s[A-Z]{2}\Z")
_NAME = re.compile(rb"[A-Za-z_][A-Za-z0-9_]{0,63}\Z")
# A reply by index: "sRA 0 ..." (CoLa A: names start with a letter, indices with a digit) or "sRA" + uint16.
_INDEX_REPLY = re.compile(rb" [0-9][0-9A-Fa-f]{0,3}(?: |\Z)|[^ ]", re.DOTALL)


def sopas_error_name(code: int) -> str:
    """Name of SOPAS error ``code`` (``"unknown SOPAS error 0x.."`` outside the table)."""
    return SOPAS_ERRORS[code] if 0 <= code < len(SOPAS_ERRORS) else f"unknown SOPAS error 0x{code:X}"


@dataclass(frozen=True)
class Message:
    """One SOPAS telegram, split into its head and its parameters.

    Attributes
    ----------
    kind : str
        Command type, e.g. ``"sRN"``, ``"sSN"``, ``"sFA"``.
    name : str
        Variable/method/event name; the index as a decimal string for ``sRI``/by-index ``sRA``;
        "" for ``sFA``.
    body : bytes
        Parameters (CoLa A text or CoLa B bytes), without the separating space.
    dialect : Dialect
    body_offset : int
        Position of ``body`` in the whole frame (for error messages with frame offsets).
    """

    kind: str
    name: str
    body: bytes
    dialect: Dialect
    body_offset: int = 0

    def reader(self, context: str | None = None):
        """A codec reader over the parameters (:class:`~.codec.TokenReader` or :class:`~.codec.BinaryReader`)."""
        return reader_for(self.dialect, self.body, context or f"{self.kind} {self.name}".strip(), self.body_offset)

    def __str__(self) -> str:
        if self.dialect is Dialect.COLA_A:
            body = self.body.decode("ascii", errors="replace")
        else:
            body = self.body.hex(" ") if len(self.body) <= 32 else self.body[:32].hex(" ") + " ..."
        head = f"{self.kind} {self.name}".strip()
        return f"{head} {body}".strip() + f" [CoLa {self.dialect.value}]"


def parse_message(frame: Frame) -> Message:
    """Split a frame's payload into a :class:`Message`.

    Raises
    ------
    ProtocolError
        If the payload does not start with a SOPAS command type (``s`` + two capitals) and, where
        one is needed, a name. Unknown but well-formed types are returned (the device answers them
        with ``sFA``).
    """
    if not isinstance(frame, Frame):
        raise InputTypeError(f"frame must be a Frame, got {type(frame).__name__}")
    p, dialect = frame.payload, frame.dialect
    base = 8 if dialect is Dialect.COLA_B else 1  # frame offset of payload[0]
    kind_raw = p[:3]
    if not _KIND.match(kind_raw):
        raise ProtocolError(
            f"not a SOPAS telegram: payload starts {p[:12]!r}, a command type is 's' plus two "
            "capitals (sRN, sWN, sMN, sEN, sRA, sSN, sFA, ...)"
        )
    kind = kind_raw.decode()
    if kind == "sFA":
        body = p[3:]
        if body[:1] == b" ":
            body = body[1:]
        return Message(kind, "", body, dialect, base + len(p) - len(body))
    if kind in ("sRI", "sWI", "sMI", "sEI") or (kind == "sRA" and _INDEX_REPLY.match(p, 3)):
        return _by_index(kind, p, dialect, base)
    if p[3:4] != b" ":
        raise ProtocolError(f"{kind}: a space must follow the command type, got {p[3:4]!r}")
    end = p.find(b" ", 4)
    end = len(p) if end < 0 else end
    name = p[4:end]
    if not _NAME.match(name):
        raise ProtocolError(f"{kind}: {name[:24]!r} is not a SOPAS name (letters, digits, underscore; 1-64 characters)")
    body = p[end + 1 :]
    return Message(kind, name.decode(), body, dialect, base + end + 1 if end < len(p) else base + len(p))


def _by_index(kind: str, p: bytes, dialect: Dialect, base: int) -> Message:
    rest = p[3:]
    space = rest[:1] == b" "
    if space:
        rest = rest[1:]
    if dialect is Dialect.COLA_A:
        end = rest.find(b" ")
        end = len(rest) if end < 0 else end
        tok, body = rest[:end], rest[end + 1 :]
        if not re.fullmatch(rb"[0-9A-Fa-f]{1,4}", tok):
            raise ProtocolError(f"{kind}: index {tok[:12]!r} is not a hex number")
        index = int(tok, 16)
    else:
        if len(rest) < 2:
            raise ProtocolError(f"{kind}: a CoLa B read by index needs a uint16 index, got {len(rest)} bytes")
        (index,) = struct.unpack(">H", rest[:2])
        body = rest[2:]
    return Message(kind, str(index), body, dialect, base + len(p) - len(body))


def build_payload(
    kind: str, name: str, params: bytes = b"", dialect: Dialect = Dialect.COLA_A, trailing_space: bool = False
) -> bytes:
    """Payload ``kind name params`` in ``dialect`` (to be framed with :func:`~.framing.encode_frame`).

    Parameters
    ----------
    kind, name : str
        Command type and name; ``name`` "" for ``sFA``.
    params : bytes
        Encoded parameters (from a :mod:`~.codec` writer).
    trailing_space : bool
        CoLa B only: end a telegram without parameters with a space after the name, as the
        TiM5xx does in its binary ``sWA`` replies (sick_scan_xd start-up log).
    """
    head = kind.encode("ascii") + (b" " + name.encode("ascii") if name else b"")
    if dialect is Dialect.COLA_A:
        return head + (b" " + params if params else b"")
    if kind == "sFA":
        return head + params  # the code follows the type directly
    if params or trailing_space:
        return head + b" " + params
    return head


def read_sopas_error(msg: Message) -> int:
    """The error code of an ``sFA`` message (CoLa A hex token; CoLa B uint16, or uint8 if only one byte)."""
    if msg.dialect is Dialect.COLA_B and len(msg.body) == 1:
        return msg.body[0]
    return msg.reader("sFA").uint(16, "error code")


__all__ = [
    "SOPAS_ERRORS",
    "REPLY_KINDS",
    "REQUEST_KINDS",
    "KNOWN_KINDS",
    "Message",
    "parse_message",
    "build_payload",
    "read_sopas_error",
    "sopas_error_name",
]
