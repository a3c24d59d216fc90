"""Line framing of the KST byte stream: never assume that one ``recv`` is one reply.

The server reads lines with Java's ``Scanner.nextLine`` (``\\n``, ``\\r\\n`` and ``\\r`` all end a
line); replies end with ``\\n``. :class:`LineSplitter` cuts whatever ``recv`` returned into complete
lines and keeps the rest; a line longer than its limit is reported (once) and dropped up to its end,
so a client or server that receives garbage without line ends cannot be made to buffer without bound.
"""

from __future__ import annotations

from ...errors import FramingError, InputTypeError

#: Default longest line [bytes, line end excluded]. The longest real KST line (a 7-joint target
#: with 17-digit values) is about 200 bytes.
DEFAULT_MAX_LINE = 4096


class LineSplitter:
    """Incremental splitter of a byte stream into ASCII text lines.

    Parameters
    ----------
    max_line : int
        Longest line accepted [bytes]; longer ones become a :class:`FramingError` item
        (reason ``"oversized"``) and are skipped up to their line end.

    Notes
    -----
    ``\\r\\n`` counts as one line end, a lone ``\\r`` or ``\\n`` as one each. A ``\\r`` at the very end
    of the fed bytes is held back until the next byte shows whether a ``\\n`` follows. Non-ASCII
    bytes are kept as U+FFFD replacement characters (the server then refuses the line as unknown).
    """

    def __init__(self, max_line: int = DEFAULT_MAX_LINE) -> None:
        if isinstance(max_line, bool) or not isinstance(max_line, int) or max_line < 16:
            raise InputTypeError(f"max_line must be an int >= 16 bytes, got {max_line!r}")
        self.max_line = max_line
        self._buf = bytearray()
        self._skipping = False  # inside an oversized line: drop up to its end

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the end of their line."""
        return len(self._buf)

    def clear(self) -> None:
        """Forget buffered bytes (after a reconnect or a resynchronisation)."""
        self._buf.clear()
        self._skipping = False

    def feed(self, data) -> list[str | FramingError]:
        """Add received bytes; return the lines they completed (without line ends), in order,
        with a :class:`FramingError` item (not raised) where an oversized line was dropped."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise InputTypeError(f"stream data must be bytes, got {type(data).__name__}")
        buf = self._buf
        buf += data
        out: list[str | FramingError] = []
        start = 0
        n = len(buf)
        while start < n:
            nl, cr = buf.find(b"\n", start), buf.find(b"\r", start)
            ends = [i for i in (nl, cr) if i >= 0]
            if not ends:
                break
            end = min(ends)
            if buf[end] == 0x0D and end + 1 == n:  # a lone \r at the end: wait for a possible \n
                break
            width = 2 if buf[end] == 0x0D and buf[end + 1] == 0x0A else 1
            if self._skipping:
                self._skipping = False
            elif end - start > self.max_line:
                out.append(
                    FramingError(
                        f"line of {end - start} bytes is longer than the limit of {self.max_line}; dropped", "oversized"
                    )
                )
            else:
                out.append(bytes(buf[start:end]).decode("ascii", errors="replace"))
            start = end + width
        del buf[:start]
        if len(buf) > self.max_line and not (len(buf) == self.max_line + 1 and buf[-1] == 0x0D):
            if not self._skipping:
                out.append(
                    FramingError(
                        f"more than {self.max_line} bytes without a line end; dropped up to the next line end",
                        "oversized",
                    )
                )
            self._skipping = True
            keep_cr = buf[-1] == 0x0D
            buf.clear()
            if keep_cr:
                buf += b"\r"
        return out


__all__ = ["LineSplitter", "DEFAULT_MAX_LINE"]
