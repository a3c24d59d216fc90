"""TimClient against TimServer over loopback, in both dialects: info, login, configuration, poll, stream,
typed errors and timeouts."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from tim_helpers import MovingObject

from safecobot.errors import (
    ConfigurationError,
    ConnectionClosedError,
    DeviceConnectionError,
    DeviceError,
    DeviceTimeoutError,
    InputValueError,
    SopasError,
    StaleScanError,
)
from safecobot.interfaces.sick import Dialect, ScanDataConfig, TimClient, TimServer

pytestmark = pytest.mark.sockets

DIALECTS = [Dialect.COLA_A, Dialect.COLA_B]


@pytest.mark.parametrize("dialect", DIALECTS)
def test_device_info_login_and_configuration(server, dialect):
    with TimClient(*server.address, dialect=dialect, timeout=1.0) as tim:
        info = tim.device_info()
        assert (info.device_type, info.firmware_version, info.serial_number, info.device_state) == (
            "TiM561",
            "V2.60",
            "17250140",
            1,
        )
        assert tim.output_range() == (3333, -450000, 2250000)
        with pytest.raises(SopasError) as denied:  # writing needs level 3
            tim.set_scan_config(ScanDataConfig(remission=1))
        assert denied.value.code == 10 and denied.value.name == "Sopas_Error_VARIABLE_WRITE_ACCESSDENIED"
        assert "sWN LMDscandatacfg" in str(denied.value)
        with pytest.raises(DeviceError, match="wrong password"):
            tim.login(3, 0x12345678)
        tim.login()
        tim.set_scan_config(ScanDataConfig(remission=1, resolution=1, device_name=1, time=1))
        assert tim.scan_config() == ScanDataConfig(remission=1, resolution=1, device_name=1, time=1)
        tim.set_output_range(3333, -450000 + 3333 * 10, 2250000 - 3333 * 10)
        tim.start_measurement()
        tim.save_parameters()
        tim.run()
        assert tim.location_name() == "not defined"
        s = tim.poll()
    assert s.command == "sRA" and s.dialect is dialect and s.n_beams == 791
    assert s.rssi_bits == 16 and s.name == "not defined" and s.time is not None
    assert np.rad2deg(s.angles_rad[0]) == pytest.approx(-135 + 10 * 0.3333)


@pytest.mark.parametrize("dialect", DIALECTS)
def test_sopas_errors_carry_the_sopas_name(server, dialect):
    with TimClient(*server.address, dialect=dialect, timeout=1.0) as tim:
        with pytest.raises(SopasError) as e:
            tim.request("sMN", "NoSuchMethod")
        assert (e.value.code, e.value.name) == (2, "Sopas_Error_METHODIN_UNKNOWNINDEX")
        with pytest.raises(SopasError) as e:
            tim.start_measurement()
        assert e.value.name == "Sopas_Error_METHODIN_ACCESSDENIED"
        assert tim.device_state() == 1  # the connection still works


@pytest.mark.parametrize("dialect", DIALECTS)
def test_stream_at_15_hz_with_counters(dialect):
    with (
        TimServer(MovingObject(), port=0, scan_rate_hz=15.0) as srv,
        TimClient(*srv.address, dialect=dialect, timeout=1.0) as tim,
    ):
        tim.start_stream()
        t0 = time.monotonic()
        scans = list(tim.scans(count=7, timeout=1.0))
        elapsed = time.monotonic() - t0
        tim.stop_stream()
        assert not tim.streaming
        with pytest.raises(StaleScanError, match="no stream started"):
            tim.read_scan(timeout=0.2)
    assert elapsed > 5 / 15  # paced at 15 Hz, never faster (the first scan comes at once or soon)
    assert [s.telegram_counter for s in scans] == list(range(1, 8))
    assert np.all(np.diff([s.scan_counter for s in scans]) == 1)
    dt_us = np.diff([s.time_since_startup_us for s in scans])
    # device time stamps: never faster than 15 Hz, and 15 Hz typically (a loaded machine may delay one)
    assert np.all(dt_us > 0.8e6 / 15) and abs(np.median(dt_us) - 1e6 / 15) < 0.2e6 / 15
    assert all(s.frequency_hz == 15.0 and s.command == "sSN" for s in scans)
    moving = [int(np.flatnonzero(s.ranges_m == 1.5)[0]) for s in scans]
    assert np.all(np.diff(moving) == 1)  # the synthetic object moves one beam per scan


def test_replies_are_found_between_streamed_scans(server):
    with TimClient(*server.address, timeout=1.0) as tim:
        tim.start_stream()
        time.sleep(0.05)  # scans pile up in front of the reply
        assert tim.serial_number() == "17250140"
        assert tim.read_scan().telegram_counter == 1  # none was lost
        polled = tim.poll()
        assert polled.command == "sRA"


def test_stale_stream_raises_stale_scan_error(server):
    with TimClient(*server.address, timeout=1.0) as tim:
        tim.login()
        tim.stop_measurement()  # the device stops producing scans
        tim.start_stream()
        while True:  # drain what was measured before
            try:
                tim.read_scan(timeout=0.1)
            except StaleScanError as exc:
                assert "no scan within 0.1 s" in str(exc)
                break
        tim.start_measurement()
        assert tim.read_scan(timeout=1.0).command == "sSN"


def test_dialect_switch_on_a_running_connection(server):
    with TimClient(*server.address, dialect=Dialect.COLA_A, timeout=1.0) as tim:
        tim.login()
        tim.set_dialect(Dialect.COLA_B)
        assert tim.dialect is Dialect.COLA_B and tim.poll().dialect is Dialect.COLA_B


def test_legacy_read_by_index(server):
    for dialect in DIALECTS:
        with TimClient(*server.address, dialect=dialect, timeout=1.0) as tim:
            r = tim.request("sRI", "0").reader()
            assert (r.string("type"), r.string("version")) == ("TiM561", "V2.60")


def test_connection_errors_and_timeouts():
    free = socket.socket()
    free.bind(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    with pytest.raises(DeviceConnectionError, match=rf"cannot connect to 127\.0\.0\.1:{port}") as refused:
        TimClient("127.0.0.1", port, connect_timeout=0.5).connect()
    assert not isinstance(refused.value, ConnectionClosedError)  # nothing was open to be closed
    assert isinstance(refused.value.__cause__, ConnectionRefusedError)
    # a peer that accepts but never answers
    mute = socket.socket()
    mute.bind(("127.0.0.1", 0))
    mute.listen(1)
    with TimClient(*mute.getsockname(), timeout=0.2) as tim:
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeoutError, match="no reply to 'sRN SCdevicestate'"):
            tim.device_state()
        assert time.monotonic() - t0 < 0.6
    mute.close()
    # a peer that hangs up mid-request
    closer = socket.socket()
    closer.bind(("127.0.0.1", 0))
    closer.listen(1)
    threading.Thread(target=lambda: closer.accept()[0].close(), daemon=True).start()
    with TimClient(*closer.getsockname(), timeout=1.0) as tim:
        with pytest.raises(ConnectionClosedError):
            tim.device_state()
        assert not tim.connected
    closer.close()
    with pytest.raises(DeviceConnectionError, match="not connected"):
        TimClient("127.0.0.1", port).poll()


@pytest.mark.parametrize(
    "kwargs, what",
    [
        (dict(timeout=0), "timeout must be a finite number > 0 s"),
        (dict(connect_timeout=float("inf")), "connect_timeout must be a finite number > 0 s"),
        (dict(port=70000), r"port must be an int in 0\.\.65535"),
        (dict(port=0), "a client needs the device's port"),
        (dict(host=None), "host must be an address or host name"),
        (dict(dialect="A"), "dialect must be a Dialect"),
    ],
)
def test_bad_settings_are_configuration_errors(kwargs, what):
    with pytest.raises(ConfigurationError, match=what):
        TimClient(**kwargs)


def test_a_level_without_a_default_password_is_refused(server):
    with TimClient(*server.address, timeout=1.0) as tim, pytest.raises(InputValueError, match="access level 7"):
        tim.login(level=7)


def test_reboot_closes_the_connection(server):
    tim = TimClient(*server.address, timeout=1.0).connect()
    tim.login()
    tim.reboot()
    assert not tim.connected
    with TimClient(*server.address, timeout=1.0) as again:
        assert again.device_state() == 1
