"""TimServer over real loopback sockets: the two drivers' start-up sequences replayed byte for byte,
several clients, slow clients, and bad input that must not break the server."""

from __future__ import annotations

import errno
import socket
import time

import numpy as np
import pytest
from tim_helpers import FAST_RATE, MovingObject, RawReader, raw_connect

from safecobot.errors import ConfigurationError, InputTypeError
from safecobot.interfaces.sick import TimServer
from safecobot.interfaces.sick.framing import Dialect, frame_cola_a
from safecobot.interfaces.sick.parser import decode_scan_message
from safecobot.interfaces.sick.sopas import read_sopas_error
from waiting import settle

pytestmark = pytest.mark.sockets

# sick_scan_xd against a TiM5xx (doc/tim5xx_startup_sequence.txt): each request as it went on the
# wire, and the payload of the real device's reply (SCdevicestate: the log's device said 0 = busy;
# a simulator that is ready says 1).
SICK_SCAN_XD = [
    (b"\x02\x02\x02\x02\x00\x00\x00\x17sMN SetAccessMode \x03\xf4\x72\x47\x44\xb3", b"sAN SetAccessMode \x01"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x0fsWN EIHstCola \x01\x09", b"sWA EIHstCola "),
    (b"\x02\x02\x02\x02\x00\x00\x00\x13sRN FirmwareVersion\x24", b"sRA FirmwareVersion \x00\x05V2.60"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x11sRN SCdevicestate\x30", b"sRA SCdevicestate \x01"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x0asRN ODoprh\x41", b"sRA ODoprh \x00\x00\x06\x8c"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x0asRN ODpwrc\x52", b"sRA ODpwrc \x00\x00\x00\x79"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x10sRN LocationName\x55", b"sRA LocationName \x00\x0bnot defined"),
    (
        b"\x02\x02\x02\x02\x00\x00\x00\x12sRN LMPoutputRange\x5e",
        b"sRA LMPoutputRange \x00\x01\x00\x00\x0d\x05\xff\xf9\x22\x30\x00\x22\x55\x10",
    ),
    (
        b"\x02\x02\x02\x02\x00\x00\x00\x21sWN LMPoutputRange "
        b"\x00\x01\x00\x00\x0d\x05\xff\xf9\x22\x30\x00\x22\x55\x10\x01",
        b"sWA LMPoutputRange ",
    ),
    (
        b"\x02\x02\x02\x02\x00\x00\x00\x12sRN LMPoutputRange\x5e",
        b"sRA LMPoutputRange \x00\x01\x00\x00\x0d\x05\xff\xf9\x22\x30\x00\x22\x55\x10",
    ),
    (
        b"\x02\x02\x02\x02\x00\x00\x00\x20sWN LMDscandatacfg \x01\x00\x01\x00\x00\x00\x00\x00\x00\x00\x01\x00\x01\x42",
        b"sWA LMDscandatacfg ",
    ),
    (
        b"\x02\x02\x02\x02\x00\x00\x00\x12sRN LMDscandatacfg\x67",
        b"sRA LMDscandatacfg \x01\x00\x01\x00\x00\x00\x00\x00\x00\x00\x01\x00\x01",
    ),
    (b"\x02\x02\x02\x02\x00\x00\x00\x10sMN LMCstartmeas\x68", b"sAN LMCstartmeas \x00"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x07sMN Run\x19", b"sAN Run \x01"),
    (b"\x02\x02\x02\x02\x00\x00\x00\x11sEN LMDscandata \x01\x33", b"sEA LMDscandata \x01"),
]

# uos/sick_tim (src/sick_tim_common.cpp): init_scanner(), then stop_scanner() on exit.
UOS_SICK_TIM = [
    (b"\x02sRI0\x03", b"sRA 0 6 TiM561 5 V2.60"),
    (b"\x02sRN SerialNumber\x03", b"sRA SerialNumber 8 17250140"),
    (b"\x02sRN FirmwareVersion\x03", b"sRA FirmwareVersion 5 V2.60"),
    (b"\x02sRN SCdevicestate\x03", b"sRA SCdevicestate 1"),
    (b"\x02sEN LMDscandata 1\x03", b"sEA LMDscandata 1"),
]


def test_sick_scan_xd_startup_sequence_byte_for_byte(server):
    with raw_connect(server) as sock:
        rd = RawReader(sock)
        for request, expected in SICK_SCAN_XD:
            sock.sendall(request)
            frame, _ = rd.reply()
            assert frame.dialect is Dialect.COLA_B and frame.payload == expected, request
        scans = [decode_scan_message(m) for m in (_next_scan(rd) for _ in range(8))]  # 6 dropped by its PLL
    for s in scans:
        assert s.command == "sSN" and s.dialect is Dialect.COLA_B and s.n_beams == 811
        assert s.rssi is not None and s.rssi_bits == 8 and s.time is not None and s.name is None
    counters = [s.telegram_counter for s in scans]
    assert counters == list(range(counters[0], counters[0] + 8))
    assert np.all(np.diff([s.scan_counter for s in scans]) >= 1)
    assert np.all(np.diff([s.time_since_startup_us for s in scans]) > 0)


def _next_scan(rd: RawReader):
    from safecobot.interfaces.sick.sopas import parse_message

    while True:
        m = parse_message(rd.frame())
        if m.kind == "sSN":
            return m


def _sick_tim_accepts(payload: bytes) -> bool:
    """The checks of uos/sick_tim's SickTim5512050001Parser::parse_datagram, on a CoLa A payload."""
    fields = payload.split(b" ")
    if len(fields) < 26 + 1 + 5 or fields[15] != b"0" or fields[20] != b"DIST1":
        return False
    n = int(fields[25], 16)
    if not 1 <= n <= 811 or len(fields) < 26 + n + 1 + 5:
        return False
    rssi = int(fields[26 + n]) > 0
    return not rssi or int(fields[26 + n + 6], 16) == n


def test_uos_sick_tim_startup_and_stop_byte_for_byte(server):
    with raw_connect(server) as sock:
        rd = RawReader(sock)
        for request, expected in UOS_SICK_TIM:
            sock.sendall(request)
            frame, _ = rd.reply()
            assert frame.dialect is Dialect.COLA_A and frame.payload == expected, request
        telegrams = [rd.frame() for _ in range(5)]
        assert all(t.payload.startswith(b"sSN LMDscandata ") and _sick_tim_accepts(t.payload) for t in telegrams)
        sock.sendall(b"\x02sEN LMDscandata 0\x03")
        frame, _ = rd.reply()
        assert frame.payload == b"sEA LMDscandata 0"
        time.sleep(3 / FAST_RATE)
        sock.settimeout(0.1)
        with pytest.raises(socket.timeout):
            rd.frame(timeout=0.1)  # nothing streams any more


def test_uos_sick_tim_reboot_sequence_closes_the_connection(server):
    with raw_connect(server) as sock:
        rd = RawReader(sock)
        sock.sendall(b"\x02sMN SetAccessMode 03 F4724744\x03")
        assert rd.reply()[0].payload == b"sAN SetAccessMode 1"
        sock.sendall(b"\x02sMN mSCreboot\x03")
        assert rd.reply()[0].payload == b"sAN mSCreboot"
        with pytest.raises((ConnectionError, OSError)):
            rd.frame(timeout=1.0)
    with raw_connect(server) as sock:  # the device is back at once
        sock.sendall(b"\x02sRN SCdevicestate\x03")
        assert RawReader(sock).reply()[0].payload == b"sRA SCdevicestate 1"


def test_each_request_is_answered_in_its_own_dialect_on_one_connection(server):
    with raw_connect(server) as sock:
        rd = RawReader(sock)
        sock.sendall(b"\x02sRN SCdevicestate\x03" + b"\x02\x02\x02\x02\x00\x00\x00\x11sRN SCdevicestate\x30")
        assert rd.reply()[0].payload == b"sRA SCdevicestate 1"
        assert rd.reply()[0].payload == b"sRA SCdevicestate \x01"


def test_two_clients_stream_at_once_in_different_dialects(server):
    with raw_connect(server) as a, raw_connect(server) as b:
        ra, rb = RawReader(a), RawReader(b)
        a.sendall(frame_cola_a("sEN LMDscandata 1"))
        b.sendall(b"\x02\x02\x02\x02\x00\x00\x00\x11sEN LMDscandata \x01\x33")
        assert ra.reply()[1].kind == "sEA" and rb.reply()[1].kind == "sEA"
        sa = [decode_scan_message(_next_scan(ra)) for _ in range(6)]
        sb = [decode_scan_message(_next_scan(rb)) for _ in range(6)]
        assert server.client_count == 2
    assert {s.dialect for s in sa} == {Dialect.COLA_A} and {s.dialect for s in sb} == {Dialect.COLA_B}
    for scans in (sa, sb):
        assert [s.telegram_counter for s in scans] == list(range(1, 7))  # per connection
        assert np.all(np.diff([s.scan_counter for s in scans]) == 1)
    assert {s.scan_counter for s in sa} & {s.scan_counter for s in sb}  # the same scans went to both


def test_garbage_oversized_and_truncated_input_do_not_break_the_server(server):
    with raw_connect(server) as bad:
        rd = RawReader(bad)
        bad.sendall(b"\xff\xfe garbage \x00\x01")
        bad.sendall(b"\x02" + b"A" * 5000 + b"\x03")  # oversized CoLa A
        assert read_sopas_error(rd.reply()[1]) == 7
        bad.sendall(b"\x02\x02\x02\x02\x7f\xff\xff\xff")  # CoLa B header announcing 2 GB
        assert read_sopas_error(rd.reply()[1]) == 7
        bad.sendall(b"\x02\x02\x02\x02\x00\x00\x00\x07sMN Run\x00")  # bad checksum: dropped
        bad.sendall(b"\x02hello world\x03")  # not SOPAS
        assert read_sopas_error(rd.reply()[1]) == 12
        bad.sendall(b"\x02sRN \x80\x81\x03")  # binary inside CoLa A
        assert read_sopas_error(rd.reply()[1]) == 17
        bad.sendall(b"\x02sRN SCdevi")  # truncated, then hang up
    with raw_connect(server) as good:
        good.sendall(b"\x02sRN SCdevicestate\x03")
        assert RawReader(good).reply()[0].payload == b"sRA SCdevicestate 1"
    assert server.running


def test_a_client_sending_only_garbage_is_disconnected(server):
    with raw_connect(server) as bad:
        bad.sendall(b"\x02x" * 200)  # 200 frames cut short
        with pytest.raises((ConnectionError, OSError)):
            rd = RawReader(bad)
            while True:
                rd.frame(timeout=2.0)


def test_a_slow_client_does_not_stall_the_others():
    src = MovingObject()
    with TimServer(src, port=0, scan_rate_hz=FAST_RATE, max_backlog=8192, send_buffer=4096) as srv:
        slow = socket.socket()
        slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
        slow.connect(srv.address)
        slow.sendall(frame_cola_a("sEN LMDscandata 1"))  # ... and never reads
        with raw_connect(srv) as fast:
            rd = RawReader(fast)
            fast.sendall(frame_cola_a("sEN LMDscandata 1"))
            rd.reply()
            t0 = time.monotonic()
            got = [decode_scan_message(_next_scan(rd)) for _ in range(60)]
            elapsed = time.monotonic() - t0
        slow.close()
    assert elapsed < 60 / FAST_RATE * 1.6  # kept the scan rate
    assert np.all(np.diff([s.telegram_counter for s in got]) == 1)
    assert srv.dropped_telegrams > 0  # the slow one lost telegrams


class _StallingSource(MovingObject):
    """MovingObject whose 3rd call is a little late and whose 6th stalls for 2.5 scan periods."""

    def __call__(self):
        scan = super().__call__()
        if scan.index in (3, 6):
            time.sleep((0.4 if scan.index == 3 else 2.5) / FAST_RATE)
        return scan


def test_device_time_stamps_keep_the_scan_schedule_when_the_source_is_late():
    with TimServer(_StallingSource(), port=0, scan_rate_hz=FAST_RATE) as srv, raw_connect(srv) as sock:
        rd = RawReader(sock)
        sock.sendall(frame_cola_a("sEN LMDscandata 1"))
        rd.reply()
        got = [decode_scan_message(_next_scan(rd)) for _ in range(12)]
    periods = np.diff([s.time_since_startup_us for s in got]) / (1e6 / FAST_RATE)
    # stamped at their slot on the schedule (as a spinning mirror's), never at the moment a late thread ran
    assert np.allclose(periods, np.rint(periods), atol=2e-4) and periods.min() >= 1
    assert periods.max() >= 2 and srv.missed_scans >= 1  # the stall skipped a revolution
    assert np.all(np.diff([s.scan_counter for s in got]) == 1)


def test_scan_source_failure_is_an_error_state_not_a_crash(server, source):
    with raw_connect(server) as sock:
        rd = RawReader(sock)

        def device_state() -> bytes:
            sock.sendall(b"\x02sRN SCdevicestate\x03")
            return rd.reply()[0].payload

        # the measurement thread notices at its next scan; when that is depends on the machine's load
        source.fail = True
        settle(device_state, lambda p: p == b"sRA SCdevicestate 2", timeout=10.0, pause=1 / FAST_RATE)
        source.fail = False
        settle(device_state, lambda p: p == b"sRA SCdevicestate 1", timeout=10.0, pause=1 / FAST_RATE)


def test_too_many_clients_are_refused_politely():
    with TimServer(MovingObject(), port=0, scan_rate_hz=FAST_RATE, max_clients=1) as srv, raw_connect(srv) as first:
        time.sleep(0.05)
        with raw_connect(srv) as second:
            assert second.recv(10) == b""  # closed at once
        first.sendall(b"\x02sRN SCdevicestate\x03")
        assert RawReader(first).reply()[0].payload == b"sRA SCdevicestate 1"


def test_stop_closes_clients_and_returns_quickly(source):
    srv = TimServer(source, port=0, scan_rate_hz=FAST_RATE).start()
    sock = raw_connect(srv)
    sock.sendall(frame_cola_a("sEN LMDscandata 1"))
    t0 = time.monotonic()
    srv.stop()
    assert time.monotonic() - t0 < 1.5 and not srv.running
    sock.settimeout(1.0)
    with pytest.raises((ConnectionError, OSError, AssertionError)):
        while True:
            assert sock.recv(65536)
    sock.close()
    srv.stop()  # idempotent


@pytest.mark.parametrize(
    "kwargs, what",
    [
        (dict(port=70000), r"port must be an int in 0\.\.65535"),
        (dict(port="2112"), r"port must be an int in 0\.\.65535"),
        (dict(host=2112), "host must be an address or host name"),
        (dict(max_clients=0), "max_clients must be an int >= 1"),
        (dict(max_backlog=10), "max_backlog must be an int >= 1024"),
        (dict(send_buffer=-1), "send_buffer must be None or an int >= 1"),
        (dict(n_beams=100), r"n_beams must be one of \[271, 811\]"),
        (dict(scan_rate_hz=0.0), "scan_rate_hz must be in"),
    ],
)
def test_bad_settings_are_configuration_errors(source, kwargs, what):
    with pytest.raises(ConfigurationError, match=what):
        TimServer(source, **kwargs)
    with pytest.raises(InputTypeError, match="scan_source must be callable"):
        TimServer("not callable")


def test_port_0_binds_a_free_port_and_a_busy_port_is_refused(source):
    with TimServer(source, port=0, scan_rate_hz=FAST_RATE) as srv:
        port = srv.port
        assert port > 0 and srv.address == ("127.0.0.1", port)
        with socket.create_connection(srv.address, timeout=2.0):
            pass  # it listens there
        second = TimServer(source, port=port, scan_rate_hz=FAST_RATE)
        busy = rf"cannot listen on TCP 127\.0\.0\.1:{port}: the port is in use"
        with pytest.raises(ConfigurationError, match=busy) as err:
            second.start()
        assert err.value.__cause__.errno == errno.EADDRINUSE
        assert not second.running and second.port == port  # nothing half started
        assert srv.running  # the first server is unaffected
    other = socket.socket()  # any listener, not only a TimServer, makes the port busy
    other.bind(("127.0.0.1", 0))
    other.listen(1)
    try:
        with pytest.raises(ConfigurationError, match="the port is in use"):
            TimServer(source, port=other.getsockname()[1]).start()
    finally:
        other.close()
    with pytest.raises(ConfigurationError, match="does not belong to this machine"):
        TimServer(source, host="192.0.2.1", port=0).start()  # TEST-NET-1: never a local address


def test_pushed_scans_are_streamed_as_they_come_with_the_stamps_given():
    """A source with its own clock pushes each scan (scan_source=None): no measurement thread runs,
    every pushed scan is streamed once, stamped with the time it was measured."""
    from safecobot.interfaces.sick import SourceScan, TimClient

    with TimServer(None, port=0, scan_rate_hz=15.0) as server:
        assert [t.name for t in server._threads] == ["tim-io"]
        with TimClient(*server.address, timeout=2.0) as client:
            client.start_stream()
            clock = server.device.clock
            t0 = clock()
            for k in range(3):
                assert server.push(SourceScan(np.full(811, 1.0 + k), None, k), measured_at=t0 + 0.5 * k)
            assert not server.push(SourceScan(np.full(811, 9.0), None, 2))  # the same index: no new scan
            scans = [client.read_scan(2.0) for _ in range(3)]
            np.testing.assert_allclose([s.ranges_m[0] for s in scans], [1.0, 2.0, 3.0])
            stamps = np.array([s.time_since_startup_us for s in scans])
            np.testing.assert_allclose(np.diff(stamps), 500_000, atol=1)
            client.login()
            client.stop_measurement()
            assert not server.push(SourceScan(np.full(811, 4.0), None, 3))  # not measuring: not taken
    with pytest.raises(InputTypeError, match="callable or None"):
        TimServer(42, port=0)
