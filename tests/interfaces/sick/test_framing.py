"""CoLa A / CoLa B frames: the documented exact bytes, round trips, and the incremental splitter."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import FramingError, InputTypeError
from safecobot.interfaces.sick.codec import BinaryWriter
from safecobot.interfaces.sick.framing import (
    Dialect,
    Frame,
    FrameSplitter,
    checksum,
    decode_frame,
    encode_frame,
    frame_cola_a,
    frame_cola_b,
)
from safecobot.interfaces.sick.sopas import build_payload


def _b(kind, name, fill=None):
    w = BinaryWriter()
    if fill:
        fill(w)
    return frame_cola_b(build_payload(kind, name, w.payload(), Dialect.COLA_B))


# CoLa B bytes of SICK's telegram listing (as sick_scan_xd sends them), written out in full.
SPEC_FRAMES = {
    "SetAccessMode": (
        lambda: _b("sMN", "SetAccessMode", lambda w: w.uint(3, 8).uint(0xF4724744, 32)),
        "02 02 02 02 00 00 00 17 73 4D 4E 20 53 65 74 41 63 63 65 73 73 4D 6F 64 65 20 03 F4 72 47 44 B3",
    ),
    "SCdevicestate": (
        lambda: _b("sRN", "SCdevicestate"),
        "02 02 02 02 00 00 00 11 73 52 4E 20 53 43 64 65 76 69 63 65 73 74 61 74 65 30",
    ),
    "Run": (lambda: _b("sMN", "Run"), "02 02 02 02 00 00 00 07 73 4D 4E 20 52 75 6E 19"),
    "poll": (
        lambda: _b("sRN", "LMDscandata"),
        "02 02 02 02 00 00 00 0F 73 52 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 05",
    ),
    "stream on": (
        lambda: _b("sEN", "LMDscandata", lambda w: w.uint(1, 8)),
        "02 02 02 02 00 00 00 11 73 45 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 01 33",
    ),
    "stream off": (
        lambda: _b("sEN", "LMDscandata", lambda w: w.uint(0, 8)),
        "02 02 02 02 00 00 00 11 73 45 4E 20 4C 4D 44 73 63 61 6E 64 61 74 61 20 00 32",
    ),
}

# (frame, payload length, checksum) of the other requests in the table and the real start-up log.
SPEC_LENGTHS = [
    (lambda: _b("sRN", "FirmwareVersion"), 0x13, 0x24),
    (lambda: _b("sRN", "LMPoutputRange"), 0x12, 0x5E),
    (lambda: _b("sMN", "LMCstartmeas"), 0x10, 0x68),
    (lambda: _b("sMN", "LMCstopmeas"), 0x0F, 0x10),
    (lambda: _b("sWN", "EIHstCola", lambda w: w.uint(1, 8)), 0x0F, 0x09),
    (lambda: _b("sRN", "ODoprh"), 0x0A, 0x41),
    (lambda: _b("sRN", "ODpwrc"), 0x0A, 0x52),
    (lambda: _b("sRN", "LocationName"), 0x10, 0x55),
    (lambda: _b("sRN", "LMDscandatacfg"), 0x12, 0x67),
    (
        lambda: _b("sWN", "LMPoutputRange", lambda w: w.uint(1, 16).uint(0xD05, 32).int(-450000, 32).int(0x225510, 32)),
        0x21,
        0x01,
    ),
    (
        lambda: _b(
            "sWN",
            "LMDscandatacfg",
            lambda w: [w.uint(v, 8) for v in (1, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1)] and w.uint(1, 16),
        ),
        0x20,
        0x42,
    ),
]


@pytest.mark.parametrize("name", SPEC_FRAMES)
def test_cola_b_frames_match_the_spec_bytes(name):
    build, expected = SPEC_FRAMES[name]
    assert build() == bytes.fromhex(expected)


@pytest.mark.parametrize("build, length, crc", SPEC_LENGTHS)
def test_cola_b_lengths_and_checksums_match_the_real_device_log(build, length, crc):
    frame = build()
    assert int.from_bytes(frame[4:8], "big") == length == len(frame) - 9
    assert frame[-1] == crc == checksum(frame[8:-1])


def test_cola_a_framing():
    assert frame_cola_a("sRN LMDscandata") == b"\x02sRN LMDscandata\x03"
    assert encode_frame(b"sRI0", Dialect.COLA_A) == b"\x02sRI0\x03"
    assert decode_frame(b"\x02sMN SetAccessMode 03 F4724744\x03") == Frame(
        Dialect.COLA_A, b"sMN SetAccessMode 03 F4724744"
    )
    for bad in (b"sRN\x03x", "sRN \x02", b"\x01"):
        with pytest.raises(FramingError):
            frame_cola_a(bad)
    with pytest.raises(FramingError, match="non-ASCII"):
        frame_cola_a("sRN Längengrad")
    with pytest.raises(InputTypeError):
        frame_cola_a(42)


@given(st.binary(max_size=300), st.sampled_from(list(Dialect)))
@settings(max_examples=60, deadline=None)
def test_round_trip_any_payload(payload, dialect):
    if dialect is Dialect.COLA_A:
        payload = bytes(b for b in payload if 0x20 <= b <= 0x7E)
    assert decode_frame(encode_frame(payload, dialect)) == Frame(dialect, payload)


def test_decode_frame_says_what_is_wrong():
    good = frame_cola_b(b"sRN LMDscandata")
    with pytest.raises(FramingError, match="checksum"):
        decode_frame(good[:-1] + bytes((good[-1] ^ 1,)))
    with pytest.raises(FramingError, match="length field"):
        decode_frame(good[:-2])
    with pytest.raises(FramingError, match="cut short"):
        decode_frame(good[:6])
    with pytest.raises(FramingError, match="ETX"):
        decode_frame(b"\x02sRN LMDscandata")
    with pytest.raises(FramingError, match="one frame only"):
        decode_frame(b"\x02sRN\x03\x02sRN\x03")
    with pytest.raises(FramingError, match="starts with"):
        decode_frame(b"hello")


def _frames(splitter, data):
    return [x for x in splitter.feed(data) if isinstance(x, Frame)]


def _errors(items):
    return [x for x in items if isinstance(x, FramingError)]


def test_splitter_byte_by_byte_both_dialects():
    a, b = frame_cola_a("sRN SCdevicestate"), frame_cola_b(b"sRA SCdevicestate \x01")
    sp = FrameSplitter()
    got = []
    for byte in a + b + a:
        got += sp.feed(bytes((byte,)))
    assert got == [
        Frame(Dialect.COLA_A, b"sRN SCdevicestate"),
        Frame(Dialect.COLA_B, b"sRA SCdevicestate \x01"),
        Frame(Dialect.COLA_A, b"sRN SCdevicestate"),
    ]
    assert sp.pending == 0


def test_splitter_skips_garbage_between_frames_and_reports_it():
    a = frame_cola_a("sRN DeviceIdent")
    items = FrameSplitter().feed(b"noise" + a + b"\xff\xfe" + a + b"more")
    assert [type(x) for x in items] == [FramingError, Frame, FramingError, Frame, FramingError]
    assert all(e.reason == "garbage" for e in _errors(items))


def test_splitter_bad_checksum_drops_that_frame_only():
    good = frame_cola_b(b"sMN Run")
    bad = bytearray(good)
    bad[-1] ^= 0xFF
    items = FrameSplitter().feed(bytes(bad) + good)
    assert isinstance(items[0], FramingError) and items[0].reason == "checksum"
    assert items[1:] == [Frame(Dialect.COLA_B, b"sMN Run")]


def test_splitter_cola_a_cut_short_resyncs_on_next_stx():
    items = FrameSplitter().feed(b"\x02sRN Ser" + b"\x02sRN SerialNumber\x03")
    assert items[0].reason == "cut" and items[1] == Frame(Dialect.COLA_A, b"sRN SerialNumber")


def test_splitter_oversized_cola_b_header_is_rejected_then_resyncs():
    sp = FrameSplitter(max_frame=64)
    huge = b"\x02\x02\x02\x02" + (10_000).to_bytes(4, "big")
    items = sp.feed(huge + frame_cola_b(b"sMN Run"))
    assert items[0].reason == "oversized" and items[0].dialect == "B" and "limit of 64" in str(items[0])
    assert items[-1] == Frame(Dialect.COLA_B, b"sMN Run")


def test_splitter_oversized_cola_a_is_dropped_to_its_etx():
    sp = FrameSplitter(max_frame=64)
    first = sp.feed(b"\x02sRN " + b"A" * 100)  # no ETX yet, already too long
    assert [e.reason for e in _errors(first)] == ["oversized"] and first[0].dialect == "A"
    rest = sp.feed(b"B" * 500 + b"\x03" + frame_cola_a("sMN Run"))
    assert [x for x in rest if isinstance(x, Frame)] == [Frame(Dialect.COLA_A, b"sMN Run")]
    # all in one chunk, the frame after the oversized one survives too
    items = FrameSplitter(max_frame=64).feed(b"\x02" + b"x" * 200 + b"\x03" + frame_cola_a("sMN Run"))
    assert items[-1] == Frame(Dialect.COLA_A, b"sMN Run")


def test_splitter_waits_for_partial_frames():
    sp = FrameSplitter()
    frame = frame_cola_b(b"sRN LMDscandata")
    assert sp.feed(frame[:3]) == [] and sp.feed(frame[3:10]) == []
    assert sp.pending == 10
    assert sp.feed(frame[10:]) == [Frame(Dialect.COLA_B, b"sRN LMDscandata")]


def test_splitter_rejects_bad_limits():
    with pytest.raises(InputTypeError):
        FrameSplitter(max_frame=4)


@given(
    st.lists(st.tuples(st.sampled_from(list(Dialect)), st.binary(min_size=1, max_size=60)), min_size=1, max_size=6),
    st.lists(st.integers(1, 40), min_size=1, max_size=30),
)
@settings(max_examples=80, deadline=None)
def test_splitter_any_chunking_gives_the_same_frames(messages, chunks):
    frames = []
    for dialect, payload in messages:
        if dialect is Dialect.COLA_A:
            payload = bytes(b for b in payload if 0x20 <= b <= 0x7E) or b"x"
        frames.append(Frame(dialect, payload))
    stream = b"".join(encode_frame(f.payload, f.dialect) for f in frames)
    sp, got, pos, i = FrameSplitter(), [], 0, 0
    while pos < len(stream):
        n = chunks[i % len(chunks)]
        got += _frames(sp, stream[pos : pos + n])
        pos, i = pos + n, i + 1
    assert got == frames
