"""TimDevice: the simulated TiM5xx's answers, access levels, configuration and scan telegrams (no sockets)."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.errors import ConfigurationError, InputShapeError, InputTypeError, NonFiniteError, ScanValueError
from safecobot.interfaces.sick.device import Session, SourceScan, TimDevice, TimIdentity
from safecobot.interfaces.sick.framing import Dialect, Frame
from safecobot.interfaces.sick.parser import parse_lmdscandata
from safecobot.interfaces.sick.sopas import build_payload, parse_message, read_sopas_error

A, B = Dialect.COLA_A, Dialect.COLA_B


def ask(device, session, payload, dialect=A):
    reply = device.handle(parse_message(Frame(dialect, payload)), session)
    return [parse_message(Frame(dialect, p)) for p in reply.payloads], reply


def one(device, session, payload, dialect=A):
    msgs, _ = ask(device, session, payload, dialect)
    assert len(msgs) == 1
    return msgs[0]


def code(msg):
    assert msg.kind == "sFA", msg
    return read_sopas_error(msg)


@pytest.fixture
def dev():
    d = TimDevice(811)
    d.accept_scan(SourceScan(np.linspace(0.0, 8.0, 811), None, 0))
    return d


def test_identity_reads_cola_a(dev):
    s = Session()
    assert one(dev, s, b"sRN DeviceIdent").body == b"6 TiM561 5 V2.60"
    assert one(dev, s, b"sRI0").body == b"6 TiM561 5 V2.60"  # uos/sick_tim
    assert one(dev, s, b"sRN SerialNumber").body == b"8 17250140"
    assert one(dev, s, b"sRN FirmwareVersion").body == b"5 V2.60"
    assert one(dev, s, b"sRN SCdevicestate").body == b"1"
    assert one(dev, s, b"sRN LocationName").body == b"B not defined"
    assert one(dev, s, b"sRN LMPoutputRange").body == b"1 D05 FFF92230 225510"
    assert one(dev, s, b"sRN LMDscandatacfg").body == b"1 0 0 0 0 0 0 0 0 0 0 1"
    assert one(dev, s, b"sRN ODoprh").body == b"68C" and one(dev, s, b"sRN ODpwrc").body == b"79"
    assert TimDevice(271).identity.device_type == "TiM551"


def test_identity_reads_cola_b_match_the_real_log(dev):
    s = Session()
    assert ask(dev, s, b"sRN FirmwareVersion", B)[1].payloads[0] == b"sRA FirmwareVersion \x00\x05V2.60"
    assert ask(dev, s, b"sRN LMPoutputRange", B)[1].payloads[0] == (
        b"sRA LMPoutputRange \x00\x01\x00\x00\x0d\x05\xff\xf9\x22\x30\x00\x22\x55\x10"
    )
    assert ask(dev, s, b"sRN LocationName", B)[1].payloads[0] == b"sRA LocationName \x00\x0bnot defined"
    assert ask(dev, s, b"sRI\x00\x00", B)[1].payloads[0] == b"sRA\x00\x00\x00\x06TiM561\x00\x05V2.60"


def test_login_levels_and_passwords(dev):
    s = Session()
    assert one(dev, s, b"sMN SetAccessMode 03 12345678").body == b"0" and s.access_level == 0
    assert one(dev, s, b"sMN SetAccessMode 3 F4724744").body == b"1" and s.access_level == 3
    assert one(dev, s, b"sMN SetAccessMode 04 81BE23AA").body == b"1" and s.access_level == 4
    assert one(dev, s, b"sMN Run").body == b"1" and s.access_level == 0  # Run logs out
    binary = b"sMN SetAccessMode \x03\xf4\x72\x47\x44"
    assert ask(dev, s, binary, B)[1].payloads[0] == b"sAN SetAccessMode \x01"


@pytest.mark.parametrize(
    "request_, expected",
    [
        (b"sWN LMDscandatacfg 01 00 1 0 0 00 00 0 0 0 1 1", 10),  # write without login
        (b"sMN LMCstartmeas", 1),  # method without login
        (b"sMN mEEwriteall", 1),
        (b"sMN mSCreboot", 1),
        (b"sRN NoSuchVariable", 3),
        (b"sWN NoSuchVariable 1", 3),
        (b"sWN SerialNumber 1 A", 10),  # read-only variable
        (b"sMN NoSuchMethod", 2),
        (b"sEN NoSuchEvent 1", 15),
        (b"sXY LMDscandata", 12),
        (b"sRA LMDscandata", 12),  # a reply type is no request
        (b"sRI 5", 3),
        (b"sEN LMDscandata 2", 4),
        (b"sEN LMDscandata", 8),  # parameter missing
        (b"sEN LMDscandata 1 1", 7),  # one too many
        (b"sEN LMDscandata Q", 17),  # not a number
        (b"sEN LMDscandata 100", 16),  # does not fit uint8
        (b"sRN LMDscandata 1", 7),
    ],
)
def test_refusals_have_the_right_sopas_code(dev, request_, expected):
    assert code(one(dev, Session(), request_)) == expected


def test_cola_b_refusal_is_sfa_with_uint16(dev):
    assert ask(dev, Session(), b"sMN NoSuchMethod", B)[1].payloads[0] == b"sFA\x00\x02"


def test_configuration_writes_need_level_3_and_are_checked(dev):
    s = Session()
    one(dev, s, b"sMN SetAccessMode 03 F4724744")
    assert one(dev, s, b"sWN LMDscandatacfg 01 00 1 1 0 00 00 0 1 0 1 +2").kind == "sWA"
    assert one(dev, s, b"sRN LMDscandatacfg").body == b"1 0 1 1 0 0 0 0 1 0 1 2"
    for bad in (
        b"sWN LMDscandatacfg 02 00 1 0 0 00 00 0 0 0 1 1",
        b"sWN LMDscandatacfg 01 00 2 0 0 00 00 0 0 0 1 1",
        b"sWN LMDscandatacfg 01 00 1 0 0 00 00 1 0 0 1 1",
        b"sWN LMDscandatacfg 01 00 1 0 0 00 00 0 0 0 1 0",
        b"sWN LMPoutputRange 1 2710 FFF92230 225510",
        b"sWN LMPoutputRange 2 D05 FFF92230 225510",
        b"sWN LMPoutputRange 1 D05 FFF00000 225510",
        b"sWN LMPoutputRange 1 D05 0 -1",
        b"sWN EIHstCola 2",
        b"sWN LFPparticle 3 +500",
        b"sWN LFPmeanfilter 1 +0 0",
    ):
        assert code(one(dev, s, bad)) == 4, bad
    assert one(dev, s, b"sWN LMPoutputRange 1 D05 -450000 +450000").kind == "sWA"
    assert one(dev, s, b"sRN LMPoutputRange").body == b"1 D05 FFF92230 6DDD0"
    assert one(dev, s, b"sWN LocationName 7 Cell A1").kind == "sWA"
    assert one(dev, s, b"sRN LocationName").body == b"7 Cell A1"
    assert code(one(dev, s, b"sWN LocationName 14 " + b"x" * 20)) == 4
    assert one(dev, s, b"sWN LFPparticle 1 +500").kind == "sWA"
    assert one(dev, s, b"sRN LFPparticle").body == b"1 1F4"
    assert one(dev, s, b"sWN LFPmeanfilter 1 +5 0").kind == "sWA"
    assert one(dev, s, b"sRN LFPmeanfilter").body == b"1 5 0"
    assert one(dev, s, b"sWN EIHstCola 1").kind == "sWA" and one(dev, s, b"sRN EIHstCola").body == b"1"


def test_poll_applies_output_range_and_scan_config(dev):
    s = Session()
    one(dev, s, b"sMN SetAccessMode 03 F4724744")
    one(dev, s, b"sWN LMPoutputRange 1 D05 -450000 +450000")  # -45 .. +45 deg SICK = -135 .. -45 ROS
    one(dev, s, b"sWN LMDscandatacfg 01 00 1 1 0 00 00 0 1 1 1 1")  # 16-bit RSSI, name, comment, time
    msgs, _ = ask(dev, s, b"sRN LMDscandata", B)
    scan = parse_lmdscandata(build_payload(msgs[0].kind, msgs[0].name, msgs[0].body, B), dialect=B)
    assert scan.command == "sRA" and scan.n_beams == 271 and scan.start_angle_sick_deg == -45.0
    assert np.rad2deg(scan.angles_rad[-1]) == pytest.approx(-45.0 - 90 + 270 * 0.3333, abs=1e-6)
    np.testing.assert_allclose(scan.ranges_m, np.round(np.linspace(0, 8, 811)[:271], 3))
    assert scan.rssi_bits == 16 and scan.rssi[0] == 0 and scan.rssi[1] == 100 * 257
    assert scan.name == "not defined" and scan.comment == "" and scan.time is not None
    assert scan.telegram_counter == 1 and s.telegram_counter == 1
    assert scan.serial_number == 17250140


def test_method_results_and_stream_subscription(dev):
    s = Session()
    one(dev, s, b"sMN SetAccessMode 03 F4724744")
    assert one(dev, s, b"sMN LMCstopmeas").body == b"0" and not dev.measuring
    assert one(dev, s, b"sMN LMCstartmeas").body == b"0" and dev.measuring
    assert one(dev, s, b"sMN mEEwriteall").body == b"1"
    assert one(dev, s, b"sEN LMDscandata 1").body == b"1" and s.streaming and s.stream_dialect is A
    assert ask(dev, s, b"sEN LMDscandata \x00", B)[1].payloads[0] == b"sEA LMDscandata \x00" and not s.streaming
    msgs, reply = ask(dev, s, b"sMN mSCreboot")
    assert msgs[0].kind == "sAN" and msgs[0].body == b"" and reply.reboot


def test_reboot_restores_saved_configuration(dev):
    s = Session()
    one(dev, s, b"sMN SetAccessMode 03 F4724744")
    one(dev, s, b"sWN LocationName 5 Saved")
    one(dev, s, b"sMN mEEwriteall")
    one(dev, s, b"sWN LocationName 7 Unsaved")
    dev.reboot()
    assert one(dev, Session(), b"sRN LocationName").body == b"5 Saved"
    assert one(dev, Session(), b"sRN ODpwrc").body == b"7A" and dev.scan_counter == 0


def test_scan_counter_wraps_and_repeated_index_is_skipped():
    d = TimDevice(271)
    d.scan_counter = 0xFFFF
    m = d.accept_scan(SourceScan(np.ones(271), None, 7))
    assert m.scan_counter == 0
    assert d.accept_scan(SourceScan(np.ones(271), None, 7)) is None
    assert d.accept_scan((np.ones(271),)).scan_counter == 1 and d.accept_scan(np.ones(271)).scan_counter == 2


def test_scans_are_stamped_at_their_measurement_time_on_the_device_clock():
    now = [100.0]
    d = TimDevice(271, clock=lambda: now[0])  # powered on at t = 100 s
    now[0] = 100.5
    assert d.time_us() == 500_000 and d.time_us(at=100.25) == 250_000
    assert d.accept_scan(np.ones(271), measured_at=100.125).time_us == 125_000
    assert d.accept_scan(np.ones(271)).time_us == 500_000  # now, without a measurement time
    assert d.time_us(at=100.0 + 2**32 / 1e6 + 1e-6) == 1  # uint32 wraps as on the device


def test_stream_output_rate_sends_every_nth_scan(dev):
    s = Session()
    one(dev, s, b"sMN SetAccessMode 03 F4724744")
    one(dev, s, b"sWN LMDscandatacfg 01 00 0 0 0 00 00 0 0 0 0 3")
    one(dev, s, b"sEN LMDscandata 1")
    assert [dev.stream_due(s) for _ in range(7)] == [True, False, False, True, False, False, True]


@pytest.mark.parametrize(
    "scan, exc",
    [
        (SourceScan(np.ones(10)), InputShapeError),
        (SourceScan(np.full(811, np.nan)), NonFiniteError),
        (SourceScan(-np.ones(811)), ScanValueError),
        (SourceScan(np.full(811, 70.0)), ScanValueError),
        (SourceScan(np.ones(811), np.full(811, 300)), ScanValueError),
        (SourceScan(np.ones(811), np.ones(10)), InputShapeError),
        (SourceScan(np.ones(811), np.full(811, np.inf)), NonFiniteError),
        (SourceScan(["far"] * 811), InputTypeError),
        ("not a scan", InputTypeError),
    ],
)
def test_bad_scans_from_the_source_are_refused(scan, exc):
    dev = TimDevice(811)
    with pytest.raises(exc, match="scan source"):
        dev.accept_scan(scan)
    assert dev.latest is None and dev.scan_counter == 0


def test_source_failure_is_reported_as_error_state(dev):
    dev.mark_source_failed()
    assert one(dev, Session(), b"sRN SCdevicestate").body == b"2"
    msgs, _ = ask(dev, Session(), b"sRN LMDscandata")
    assert parse_lmdscandata(build_payload("sRA", "LMDscandata", msgs[0].body, A)).device_status == (0, 1)


def test_poll_before_the_first_scan_is_busy():
    assert code(one(TimDevice(811), Session(), b"sRN LMDscandata")) == 13


def test_bad_construction():
    with pytest.raises(ConfigurationError, match=r"n_beams must be one of \[271, 811\]"):
        TimDevice(100)
    with pytest.raises(ConfigurationError, match=r"scan_rate_hz must be in \(0, 1000\] Hz"):
        TimDevice(811, scan_rate_hz=0)
    with pytest.raises(ConfigurationError, match="serial must be up to 9 digits"):
        TimDevice(811, identity=TimIdentity(serial="ABC"))
