"""parse_lmdscandata on hand-written telegrams of both dialects, and on every kind of broken one."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import FramingError, InputTypeError, ProtocolError, TelegramError
from safecobot.interfaces.sick.framing import Dialect, frame_cola_a, frame_cola_b
from safecobot.interfaces.sick.parser import parse_lmdscandata
from safecobot.interfaces.sick.scan import ScanTime

# A TiM551-style poll reply, 5 beams from -45 deg at 1 deg, 8-bit RSSI, device name with a space.
COLA_A = (
    "sRA LMDscandata 1 1 107375C 0 0 2A 3B 1E8480 1E8C50 0 0 1 0 0 5DC 36 0 1 "
    "DIST1 3F800000 00000000 FFF92230 2710 5 0 3E8 7D0 FFFF 1F4 "
    "1 RSSI1 3F800000 00000000 FFF92230 2710 5 0 64 C8 FF 10 "
    "0 1 B not defined 0 0 0"
)
# The same with an encoder, no RSSI, no name, and the time block 2024-05-01 12:34:56.500000.
COLA_A_TIME = (
    "sSN LMDscandata 1 1 107375C 0 0 2A 3B 1E8480 1E8C50 0 0 1 0 0 5DC 36 1 3E8 A 1 "
    "DIST1 3F800000 00000000 FFF92230 2710 5 0 3E8 7D0 FFFF 1F4 "
    "0 0 0 0 1 7E8 5 1 C 22 38 7A120 0"
)


def _cola_b_payload(rssi16=False, name=b"not defined", time=True, encoders=((1000, 10),)) -> bytes:
    """Hand-packed binary telegram (independent of the package's writers)."""
    p = b"sSN LMDscandata "
    p += struct.pack(">HHIBBHHIIBBBBH", 1, 1, 0x107375C, 0, 0, 0x2A, 0x3B, 2_000_000, 2_002_000, 0, 0, 1, 0, 0)
    p += struct.pack(">II", 1500, 162)
    p += struct.pack(">H", len(encoders)) + b"".join(struct.pack(">IH", *e) for e in encoders)
    dist = [0, 1000, 2000, 0xFFFF, 500]
    rssi = [0, 100, 200, 65535, 16] if rssi16 else [0, 100, 200, 255, 16]
    header = lambda name: name + struct.pack(">ffiHH", 1.0, 0.0, -450000, 3333, 5)  # noqa: E731
    p += struct.pack(">H", 2 if rssi16 else 1) + header(b"DIST1") + struct.pack(">5H", *dist)
    if rssi16:
        p += header(b"RSSI1") + struct.pack(">5H", *rssi) + struct.pack(">H", 0)
    else:
        p += struct.pack(">H", 1) + header(b"RSSI1") + struct.pack(">5B", *rssi)
    p += struct.pack(">H", 0)  # position
    p += struct.pack(">HH", 1, len(name)) + name if name is not None else struct.pack(">H", 0)
    p += struct.pack(">H", 0)  # comment
    p += struct.pack(">HHBBBBBI", 1, 2024, 5, 1, 12, 34, 56, 500_000) if time else struct.pack(">H", 0)
    p += struct.pack(">H", 0)  # event
    return p


def test_cola_a_all_header_fields():
    s = parse_lmdscandata(COLA_A)
    assert s.command == "sRA" and s.dialect is Dialect.COLA_A
    assert (s.version, s.device_number, s.serial_number) == (1, 1, 0x107375C)
    assert s.device_status == (0, 0) and s.input_status == (0, 0) and s.output_status == (1, 0)
    assert (s.telegram_counter, s.scan_counter) == (0x2A, 0x3B)
    assert (s.time_since_startup_us, s.time_of_transmission_us) == (2_000_000, 2_002_000)
    assert s.layer_angle == 0
    assert s.frequency_hz == 15.0 and s.measurement_frequency_hz == 5400.0
    assert s.scan_period_s == pytest.approx(1 / 15) and s.time_increment_s == pytest.approx(1 / 5400)
    assert (s.scale_factor, s.scale_offset) == (1.0, 0.0)
    assert s.start_angle_sick_deg == -45.0 and s.angular_step_deg == 1.0
    np.testing.assert_array_equal(s.ranges_m, [0.0, 1.0, 2.0, 65.535, 0.5])
    np.testing.assert_allclose(np.rad2deg(s.angles_rad), [-135, -134, -133, -132, -131])
    np.testing.assert_array_equal(s.rssi, [0, 100, 200, 255, 16])
    assert s.rssi_bits == 8
    assert s.name == "not defined" and s.comment is None and s.time is None
    assert s.position_flag == 0 and s.event_flag == 0 and s.encoders == ()
    assert s.ranges_m.dtype == np.float64 and not s.ranges_m.flags.writeable
    assert s.n_beams == 5 and s.valid.sum() == 4


def test_cola_a_framed_str_and_bytes_agree():
    a = parse_lmdscandata("\x02" + COLA_A + "\x03")
    b = parse_lmdscandata(frame_cola_a(COLA_A))
    c = parse_lmdscandata(COLA_A.encode())
    for s in (b, c):
        np.testing.assert_array_equal(s.ranges_m, a.ranges_m)
        assert s.name == a.name


def test_cola_a_time_block_and_encoder():
    s = parse_lmdscandata(COLA_A_TIME)
    assert s.command == "sSN" and s.rssi is None and s.name is None
    assert s.time == ScanTime(2024, 5, 1, 12, 34, 56, 500_000)
    assert s.time.to_datetime().isoformat() == "2024-05-01T12:34:56.500000"
    assert len(s.encoders) == 1 and (s.encoders[0].position, s.encoders[0].speed) == (1000, 10)


def test_cola_b_offsets_match_the_spec_table():
    frame = frame_cola_b(_cola_b_payload(encoders=()))
    assert frame[8:11] == b"sSN" and frame[12:23] == b"LMDscandata"
    assert frame[24:26] == b"\x00\x01"  # version number
    assert frame[34:36] == b"\x00\x2a"  # telegram counter
    assert frame[52:56] == struct.pack(">I", 1500)  # scanning frequency
    assert frame[64:69] == b"DIST1"  # channel at 64 + 6 * n_encoders
    assert frame[64 + 13 : 64 + 17] == struct.pack(">i", -450000)
    s = parse_lmdscandata(frame)
    assert s.dialect is Dialect.COLA_B and s.telegram_counter == 0x2A


def test_cola_b_8bit_rssi_name_time_encoder():
    s = parse_lmdscandata(frame_cola_b(_cola_b_payload()))
    np.testing.assert_array_equal(s.ranges_m, [0.0, 1.0, 2.0, 65.535, 0.5])
    np.testing.assert_allclose(np.rad2deg(s.angles_rad), -135 + 0.3333 * np.arange(5))
    np.testing.assert_array_equal(s.rssi, [0, 100, 200, 255, 16])
    assert s.rssi_bits == 8 and s.measurement_frequency_hz == 16200.0
    assert s.name == "not defined" and s.time == ScanTime(2024, 5, 1, 12, 34, 56, 500_000)
    assert s.encoders[0].position == 1000


def test_cola_b_16bit_rssi_channel_and_bare_payload():
    payload = _cola_b_payload(rssi16=True, name=None, time=False, encoders=())
    for s in (parse_lmdscandata(payload), parse_lmdscandata(payload, dialect=Dialect.COLA_B)):
        np.testing.assert_array_equal(s.rssi, [0, 100, 200, 65535, 16])
        assert s.rssi_bits == 16 and s.name is None and s.time is None


def test_name_and_comment_with_spaces():
    text = COLA_A.replace("0 1 B not defined 0 0 0", "0 1 D  Scipio  LRF  1 7 a b c d 0 0")
    s = parse_lmdscandata(text)
    assert s.name == " Scipio  LRF " and s.comment == "a b c d"


def test_scale_factor_is_applied_and_zero_stays_no_echo():
    text = COLA_A.replace("DIST1 3F800000 00000000", "DIST1 40000000 41200000")  # scale 2, offset 10 mm
    s = parse_lmdscandata(text)
    np.testing.assert_allclose(s.ranges_m, [0.0, 2.01, 4.01, 131.08, 1.01])


def test_extra_channels_are_listed():
    text = COLA_A.replace("0 1 DIST1", "0 2 DIST2 3F800000 00000000 FFF92230 2710 1 5 DIST1")
    s = parse_lmdscandata(text)
    assert s.extra_channels == ("DIST2",) and s.ranges_m[1] == 1.0


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("2710 5 0 3E8 7D0 FFFF 1F4 1", "2710 6 0 3E8 7D0 FFFF 1F4 1", ""),  # count larger than the data
        ("FFFF 1F4 1 RSSI1", "FFFF 1F4 2 RSSI1", ""),  # 8-bit channel count
        ("2710 5 0 64 C8 FF 10", "2710 4 0 64 C8 FF", "RSSI1 number of data"),  # RSSI count != DIST count
        ("00000000 FFF92230 2710 5 0 64", "00000000 FFF92231 2710 5 0 64", "RSSI1 start angle"),
        ("0 3E8 7D0 FFFF 1F4", "0 3E8 7G0 FFFF 1F4", "DIST1 data [2]"),  # bad hex
        ("0 3E8 7D0 FFFF 1F4", "0 3E8 10000 FFFF 1F4", "DIST1 data [2]"),  # does not fit uint16
        ("5DC 36", "5DC +-36", "measurement frequency"),
        ("DIST1 3F800000", "DIST1 7FC00000", "DIST1 scale factor"),  # NaN scale
        ("DIST1 3F800000", "DIST1 BF800000", "DIST1 scale factor"),  # negative scale
        ("DIST1 3F800000", "DIST9 3F800000", "16-bit channel 0 content"),
        ("2710 5 0 3E8", "0 5 0 3E8", "DIST1 angular step"),
        ("B not defined 0 0 0", "C not defined 0 0 0", "device name"),
        ("B not defined 0 0 0", "B not defined 0 2 0", "time flag"),
        ("B not defined 0 0 0", "B not defined 0 0 1", "event flag"),
        ("0 1 B not defined", "1 1 B not defined", "position flag"),
        ("not defined 0 0 0", "not defined 0 0 0 0", "end"),  # trailing token
    ],
)
def test_malformed_cola_a_names_the_field(old, new, field):
    bad = COLA_A.replace(old, new)
    assert bad != COLA_A
    with pytest.raises(TelegramError) as info:
        parse_lmdscandata(bad)
    if field:
        assert info.value.field == field


def test_time_block_values_are_checked():
    with pytest.raises(TelegramError, match="'month' = 13"):
        parse_lmdscandata(COLA_A_TIME.replace("7E8 5 1", "7E8 D 1"))


def test_wrong_telegram_kind_or_type():
    with pytest.raises(ProtocolError, match="LMDscandata"):
        parse_lmdscandata("sRA LMPoutputRange 1 D05 FFF92230 225510")
    with pytest.raises(ProtocolError):
        parse_lmdscandata("sEA LMDscandata 1")
    with pytest.raises(InputTypeError):
        parse_lmdscandata(42)
    with pytest.raises(InputTypeError):
        parse_lmdscandata("sSN LMDscandata", dialect=Dialect.COLA_B)
    with pytest.raises(TelegramError):
        parse_lmdscandata("sSN LMDscandata 1 ä")


def test_bad_checksum_and_bad_framing():
    frame = bytearray(frame_cola_b(_cola_b_payload()))
    frame[-1] ^= 0x55
    with pytest.raises(FramingError, match="checksum"):
        parse_lmdscandata(bytes(frame))
    with pytest.raises(FramingError):
        parse_lmdscandata(b"\x02" + COLA_A.encode())  # no ETX


def test_truncated_at_every_byte_position_both_dialects():
    payloads = {Dialect.COLA_B: _cola_b_payload(), Dialect.COLA_A: COLA_A.encode()}
    for dialect, payload in payloads.items():
        frame = frame_cola_b(payload) if dialect is Dialect.COLA_B else frame_cola_a(payload)
        for cut in range(len(frame)):  # a frame cut short: a framing error
            with pytest.raises(ProtocolError):
                parse_lmdscandata(frame[:cut])
        for cut in range(len(payload)):  # a well-framed but short telegram: says which field
            short = payload[:cut]
            framed = frame_cola_b(short) if dialect is Dialect.COLA_B else frame_cola_a(short)
            with pytest.raises(ProtocolError) as info:
                parse_lmdscandata(framed)
            if cut > len(b"sSN LMDscandata "):
                assert isinstance(info.value, TelegramError) and info.value.field, (dialect, cut)


@given(st.integers(0, 10_000), st.integers(0, 255))
@settings(max_examples=150, deadline=None)
def test_corrupted_bytes_never_escape_as_other_errors_or_nan(pos, value):
    payload = bytearray(_cola_b_payload())
    payload[pos % len(payload)] = value
    try:
        s = parse_lmdscandata(frame_cola_b(bytes(payload)))
    except ProtocolError:
        return
    assert np.isfinite(s.ranges_m).all() and np.isfinite(s.angles_rad).all() and (s.ranges_m >= 0).all()


@given(st.text(st.sampled_from("0123456789ABCDEF +-"), max_size=12), st.integers(0, 400))
@settings(max_examples=150, deadline=None)
def test_corrupted_cola_a_text_never_escapes(junk, pos):
    text = COLA_A[:pos] + junk + COLA_A[pos + len(junk) :]
    try:
        s = parse_lmdscandata(text)
    except ProtocolError:
        return
    assert np.isfinite(s.ranges_m).all()
