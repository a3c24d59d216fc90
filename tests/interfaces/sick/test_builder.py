"""build_lmdscandata: round trips through the parser in both dialects, and refusals of bad scans."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from safecobot.errors import InputShapeError, NonFiniteError, TelegramError
from safecobot.interfaces.sick.builder import build_lmdscandata, measurement_frequency_field
from safecobot.interfaces.sick.framing import Dialect, decode_frame
from safecobot.interfaces.sick.parser import parse_lmdscandata
from safecobot.interfaces.sick.scan import Encoder, ScanTime

printable = st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=24)


@st.composite
def scans(draw):
    n = draw(st.sampled_from([1, 5, 271, 811]))
    mm = draw(arrays(np.int64, n, elements=st.integers(0, 65535)))
    bits = draw(st.sampled_from([8, 16]))
    rssi = draw(st.none() | arrays(np.int64, n, elements=st.integers(0, (1 << bits) - 1)))
    return dict(
        ranges_m=mm / 1000.0,
        rssi=rssi,
        rssi_bits=bits,
        dialect=draw(st.sampled_from(list(Dialect))),
        command=draw(st.sampled_from(["sSN", "sRA"])),
        telegram_counter=draw(st.integers(0, 0xFFFF)),
        scan_counter=draw(st.integers(0, 0xFFFF)),
        time_since_startup_us=draw(st.integers(0, 2**32 - 1)),
        time_of_transmission_us=draw(st.integers(0, 2**32 - 1)),
        serial_number=draw(st.integers(0, 2**32 - 1)),
        device_status=(0, draw(st.integers(0, 1))),
        output_status=(draw(st.integers(0, 255)), 0),
        angular_step=None if n in (271, 811) else draw(st.integers(1, 20000)),
        start_angle=draw(st.integers(-450000, 450000)),
        encoders=draw(st.lists(st.tuples(st.integers(0, 2**32 - 1), st.integers(0, 65535)), max_size=2)),
        name=draw(st.none() | printable),
        comment=draw(st.none() | printable),
        time=draw(st.none() | st.datetimes(dt.datetime(2000, 1, 1), dt.datetime(2099, 12, 31))),
    )


@given(scans())
@settings(max_examples=60, deadline=None)
def test_round_trip_every_field(kw):
    s = parse_lmdscandata(build_lmdscandata(**kw))
    np.testing.assert_array_equal(s.ranges_m, kw["ranges_m"])
    assert s.dialect is kw["dialect"] and s.command == kw["command"]
    if kw["rssi"] is None:
        assert s.rssi is None
    else:
        np.testing.assert_array_equal(s.rssi, kw["rssi"])
        assert s.rssi_bits == kw["rssi_bits"]
    for key in (
        "telegram_counter",
        "scan_counter",
        "time_since_startup_us",
        "time_of_transmission_us",
        "serial_number",
        "device_status",
        "output_status",
        "name",
        "comment",
    ):
        assert getattr(s, key) == kw[key], key
    assert s.encoders == tuple(Encoder(*e) for e in kw["encoders"])
    assert s.time == (None if kw["time"] is None else ScanTime.from_datetime(kw["time"]))
    assert s.start_angle_sick_deg == pytest.approx(kw["start_angle"] * 1e-4)
    assert np.rad2deg(s.angles_rad[0]) == pytest.approx(kw["start_angle"] * 1e-4 - 90.0)


def test_tim5xx_defaults_and_field_values():
    s = parse_lmdscandata(build_lmdscandata(np.full(811, 2.0)))
    assert s.frequency_hz == 15.0 and s.measurement_frequency_hz == 16200.0
    assert s.angular_step_deg == pytest.approx(0.3333) and s.start_angle_sick_deg == -45.0
    assert np.rad2deg(s.angles_rad[[0, 405]]) == pytest.approx([-135.0, -0.0135])
    assert measurement_frequency_field(15.0, 10000) == 0x36 and measurement_frequency_field(15.0, 3333) == 0xA2
    frame = build_lmdscandata(np.full(271, 1.0), dialect=Dialect.COLA_A)
    assert frame.startswith(
        b"\x02sSN LMDscandata 1 1 0 0 0 0 0 0 0 0 0 0 0 0 5DC 36 0 1 DIST1 3F800000 00000000 FFF92230 2710 10F 3E8 3E8"
    )
    assert frame.endswith(b" 0 0 0 0 0 0\x03")  # no 8-bit channel, then the trailer 0 0 0 0 0
    assert decode_frame(
        build_lmdscandata([1.0], angular_step=100, framed=True, dialect=Dialect.COLA_B)
    ).payload == build_lmdscandata([1.0], angular_step=100, framed=False, dialect=Dialect.COLA_B)


def test_millimetre_rounding():
    s = parse_lmdscandata(build_lmdscandata(np.array([0.0, 1.2344, 1.2346, 0.0006]), angular_step=10000))
    np.testing.assert_array_equal(s.ranges_m, [0.0, 1.234, 1.235, 0.001])


@pytest.mark.parametrize(
    "ranges, exc",
    [
        (np.array([1.0, np.nan]), NonFiniteError),
        (np.array([1.0, np.inf]), NonFiniteError),
        (np.array([1.0, -0.1]), TelegramError),
        (np.array([1.0, 70.0]), TelegramError),
        (np.array([1.0, 0.0001]), TelegramError),  # positive but rounds to "no echo"
        (np.zeros((2, 2)), InputShapeError),
        (np.zeros(0), InputShapeError),
        (np.zeros(7), InputShapeError),  # not a TiM grid and no angular_step
    ],
)
def test_bad_ranges_are_refused(ranges, exc):
    with pytest.raises(exc):
        build_lmdscandata(ranges)


def test_bad_rssi_and_fields_are_refused():
    r = np.ones(271)
    with pytest.raises(InputShapeError):
        build_lmdscandata(r, rssi=np.ones(5, dtype=int))
    with pytest.raises(TelegramError, match=r"0\.\.255"):
        build_lmdscandata(r, rssi=np.full(271, 300))
    with pytest.raises(TelegramError):
        build_lmdscandata(r, rssi=np.full(271, 0.5))
    with pytest.raises(TelegramError, match="uint16"):
        build_lmdscandata(r, telegram_counter=70000)
    with pytest.raises(TelegramError, match="command"):
        build_lmdscandata(r, command="sRN")
    with pytest.raises(TelegramError, match="ASCII"):
        build_lmdscandata(r, name="Kühlraum")
