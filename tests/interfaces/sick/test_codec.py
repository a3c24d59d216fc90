"""CoLa A tokens (hex, signed decimal, two's complement, strings with spaces) and CoLa B big-endian values."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import InputTypeError, TelegramError
from safecobot.interfaces.sick.codec import BinaryReader, BinaryWriter, TokenReader, TokenWriter


def test_cola_a_numbers_hex_and_signed_decimal():
    r = TokenReader(b"5DC +500 -45 FFF92230 3F800000 +1.5 ff")
    assert r.uint(32, "f") == 1500
    assert r.uint(16, "p") == 500
    assert r.int(32, "d") == -45
    assert r.int(32, "start angle") == -450000  # hex of a signed field: two's complement
    assert r.float32("scale") == 1.0
    assert r.float32("decimal float") == 1.5
    assert r.uint(8, "lower-case hex") == 255
    assert r.at_end()
    r.expect_end()


def test_cola_a_string_with_spaces_and_empty_string():
    r = TokenReader(b"B not defined 0 1")
    assert r.string("name") == "not defined"
    assert r.string("comment") == ""
    assert r.uint(16, "next") == 1


@pytest.mark.parametrize(
    "text, call, reason",
    [
        (b"", lambda r: r.uint(16, "x"), "truncated"),
        (b"12  3", lambda r: (r.uint(16, "a"), r.uint(16, "b")), "syntax"),
        (b"G1", lambda r: r.uint(16, "x"), "syntax"),
        (b"0x10", lambda r: r.uint(16, "x"), "syntax"),
        (b"1_0", lambda r: r.uint(16, "x"), "syntax"),
        (b"10000", lambda r: r.uint(16, "x"), "range"),
        (b"-1", lambda r: r.uint(16, "x"), "range"),
        (b"+70000", lambda r: r.uint(16, "x"), "range"),
        (b"+2147483648", lambda r: r.int(32, "x"), "range"),
        (b"7FC00000", lambda r: r.float32("x"), "range"),  # NaN bits
        (b"7F800000", lambda r: r.float32("x"), "range"),  # +inf bits
        (b"B not", lambda r: r.string("name"), "truncated"),
        (b"3 abcd", lambda r: r.string("name"), "syntax"),  # longer than its length
        (b"1 2", lambda r: (r.uint(8, "a"), r.expect_end()), "trailing"),
        (b"DIST", lambda r: r.fixed(5, "content"), "syntax"),
    ],
)
def test_cola_a_errors_name_the_field_and_the_reason(text, call, reason):
    with pytest.raises(TelegramError) as info:
        call(TokenReader(text, "test"))
    assert info.value.reason == reason
    assert info.value.field in str(info.value) or info.value.reason == "trailing"


def test_cola_a_array_fast_and_slow_paths_agree():
    assert TokenReader(b"0 1 FFFF 2").uint_array(4, 16, "d").tolist() == [0, 1, 65535, 2]
    assert TokenReader(b"+3 1 +65535").uint_array(3, 16, "d").tolist() == [3, 1, 65535]
    with pytest.raises(TelegramError, match=r"d \[2\]"):
        TokenReader(b"1 2 10000").uint_array(3, 16, "d")
    with pytest.raises(TelegramError, match="missing"):
        TokenReader(b"1 2").uint_array(3, 16, "d")


def test_cola_b_values_big_endian():
    data = bytes.fromhex("0001 FFF92230 3F800000 000B") + b"not defined" + b"\x05"
    r = BinaryReader(data, "t", offset=8)
    assert r.uint(16, "a") == 1 and r.int(32, "start") == -450000 and r.float32("s") == 1.0
    assert r.string("name") == "not defined" and r.uint(8, "b") == 5 and r.at_end()
    with pytest.raises(TelegramError, match="at byte 32") as info:
        r.uint(16, "beyond")
    assert info.value.reason == "truncated"


def test_cola_b_nan_float_and_trailing_bytes():
    with pytest.raises(TelegramError, match="finite"):
        BinaryReader(bytes.fromhex("7FC00000")).float32("scale")
    r = BinaryReader(b"\x00\x01\x02")
    r.uint(16, "a")
    with pytest.raises(TelegramError) as info:
        r.expect_end()
    assert info.value.reason == "trailing"


def test_writers_refuse_values_that_do_not_fit():
    for w in (TokenWriter(), BinaryWriter()):
        with pytest.raises(TelegramError, match="uint16"):
            w.uint(70000, 16, "count")
        with pytest.raises(TelegramError):
            w.int(-(1 << 31) - 1, 32, "angle")
        with pytest.raises(TelegramError, match="finite"):
            w.float32(float("nan"), "scale")
        with pytest.raises(TelegramError, match="ASCII"):
            w.string("Grüße", "name")
        with pytest.raises(InputTypeError):
            w.uint(1.5, 16, "count")
        with pytest.raises(TelegramError):
            w.uint_array(np.array([1, 256]), 8, "rssi")


def test_token_writer_style_matches_the_device():
    w = TokenWriter().uint(1, 16).uint(0xD05, 32).int(-450000, 32).int(0x225510, 32)
    assert w.payload() == b"1 D05 FFF92230 225510"  # as in "sRA LMPoutputRange 1 D05 FFF92230 225510"
    assert TokenWriter().int(500, 16, decimal=True).int(-5, 16, decimal=True).payload() == b"+500 -5"
    assert TokenWriter().float32(1.0).float32(0.0).payload() == b"3F800000 00000000"
    assert TokenWriter().string("not defined").string("").uint(0, 16).payload() == b"B not defined 0 0"


values = st.tuples(
    st.integers(0, 255),
    st.integers(0, 65535),
    st.integers(0, 2**32 - 1),
    st.integers(-(2**31), 2**31 - 1),
    st.floats(-1e6, 1e6, width=32),
    st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=20),
    st.lists(st.integers(0, 65535), max_size=20),
)


@given(values)
@settings(max_examples=80, deadline=None)
def test_writer_reader_round_trip_both_dialects(v):
    u8, u16, u32, i32, f32, text, arr = v
    for writer, reader in ((TokenWriter, TokenReader), (BinaryWriter, BinaryReader)):
        w = writer().uint(u8, 8).uint(u16, 16).uint(u32, 32).int(i32, 32).float32(f32).string(text)
        w.uint(len(arr), 16).uint_array(np.array(arr, dtype=np.int64), 16).uint(7, 8)
        r = reader(w.payload())
        got = (r.uint(8, "a"), r.uint(16, "b"), r.uint(32, "c"), r.int(32, "d"), r.float32("e"), r.string("f"))
        assert got == (u8, u16, u32, i32, f32, text)
        n = r.uint(16, "n")
        assert r.uint_array(n, 16, "arr").tolist() == arr
        assert r.uint(8, "last") == 7
        r.expect_end()
