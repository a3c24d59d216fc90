"""The command line's promise for bad input, checked in one place: exit code 2 and one line naming it."""

from __future__ import annotations


def one_line_error(r, *needles: str) -> str:
    """``r`` (a CLI run result with ``code`` and ``err``) failed with exit code 2 and one line on stderr,
    no traceback, containing every needle; returns that line."""
    assert r.code == 2, r
    line = r.err.strip()
    assert "\n" not in line and "Traceback" not in r.err, r.err
    for n in needles:
        assert n in line, line
    return line
