"""Line framing: split and coalesced receives, every line end, oversized lines."""

from __future__ import annotations

import pytest

from safecobot.errors import FramingError, InputTypeError
from safecobot.interfaces.kst import LineSplitter


def test_coalesced_replies_are_two_lines():
    assert LineSplitter().feed(b"done\ndone\n") == ["done", "done"]


def test_a_reply_split_over_many_receives():
    s = LineSplitter()
    out = []
    for b in b"0.0_1.5_\ndone\n":
        out += s.feed(bytes([b]))
    assert out == ["0.0_1.5_", "done"]
    assert s.pending == 0


def test_all_line_ends_and_empty_lines():
    s = LineSplitter()
    assert s.feed(b"a\r\nb\rc\n\n1\n\n") == ["a", "b", "c", "", "1", ""]


def test_cr_at_the_end_waits_for_a_possible_lf():
    s = LineSplitter()
    assert s.feed(b"a\r") == []
    assert s.feed(b"\nb\n") == ["a", "b"]


def test_oversized_line_is_reported_once_and_skipped():
    s = LineSplitter(max_line=16)
    out = s.feed(b"x" * 40)
    assert len(out) == 1 and isinstance(out[0], FramingError) and out[0].reason == "oversized"
    assert s.pending == 0
    assert s.feed(b"x" * 40) == []  # still the same line
    assert s.feed(b"yy\ndone\n") == ["done"]


def test_oversized_line_within_one_feed():
    out = LineSplitter(max_line=16).feed(b"z" * 30 + b"\nok\n")
    assert isinstance(out[0], FramingError) and out[1:] == ["ok"]


def test_non_ascii_is_replaced_not_raised():
    assert LineSplitter().feed(b"\xff\xfe\n") == ["\ufffd\ufffd"]


def test_bad_arguments():
    with pytest.raises(InputTypeError):
        LineSplitter(max_line=2)
    with pytest.raises(InputTypeError):
        LineSplitter().feed("text")
    s = LineSplitter()
    s.feed(b"abc")
    s.clear()
    assert s.pending == 0
