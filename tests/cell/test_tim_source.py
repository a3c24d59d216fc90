"""TimScanSource against the simulated TiM5xx over loopback: layout check, samples, timing, reconnection."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from safecobot.cell import ScanSource, is_stale
from safecobot.cell.addresses import DeviceAddress
from safecobot.cell.tim_source import TimScanSource, check_layout
from safecobot.errors import ConfigurationError, DeviceConnectionError
from safecobot.interfaces.sick import Dialect, SourceScan, TimServer
from waiting import settle

pytestmark = pytest.mark.sockets

RATE = 50.0  # Hz: faster than the device's 15 Hz so that the tests take a fraction of a second


class Ramp:
    """A scan source whose every scan is known: beam i reads 1 m + i mm + k cm for scan k (k = 1, 2, ...)."""

    def __init__(self, n: int = 811) -> None:
        self.n, self.k = n, 0

    def __call__(self) -> SourceScan:
        self.k += 1
        r = 1.0 + 1e-3 * np.arange(self.n) + 0.01 * self.k
        r[:5] = 0.0  # no echo
        return SourceScan(r, None, self.k)


def address(server) -> DeviceAddress:
    return DeviceAddress("tim", *server.address)


@pytest.fixture
def server():
    with TimServer(Ramp(), port=0, scan_rate_hz=RATE) as srv:
        yield srv


def test_beam_angles_and_ranges_are_the_devices(server):
    with TimScanSource(address(server), "TiM571", stale_after=1.0) as src:
        assert isinstance(src, ScanSource)
        # TiM561/571: 811 beams 0.3333 deg apart from SICK -45 deg = ROS -135 deg, counter-clockwise
        expected = np.deg2rad(-135.0 + 0.3333 * np.arange(811))
        np.testing.assert_allclose(src.angles, expected, atol=1e-9)
        assert src.rate_hz == pytest.approx(RATE) and src.ident == "TiM561"
        sample = settle(lambda: src.poll(0.0), lambda s: s is not None, timeout=10)
        r = sample.ranges
        assert r.shape == (811,) and not r.flags.writeable
        assert (r[:5] == 0.0).all()  # no echo stays 0
        k = round((r[5] - 1.005) / 0.01)  # which scan of the source this is
        np.testing.assert_allclose(r[5:], 1.0 + 1e-3 * np.arange(5, 811) + 0.01 * k, atol=0.5e-3)  # mm on the wire


def test_cola_b_requests_read_the_same_scans(server):
    with TimScanSource(address(server), "TiM561", dialect=Dialect.COLA_B) as src:
        sample = settle(lambda: src.poll(0.0), lambda s: s is not None, timeout=10)
        assert sample.ranges.shape == (811,) and sample.ranges[-1] > 1.8


def test_poll_hands_over_the_newest_unseen_scan_once_and_counts_the_rest(server):
    with TimScanSource(address(server), "TiM571") as src:
        settle(lambda: src.latest(), lambda s: s is not None, timeout=10)
        src.poll(0.0)
        assert src.poll(0.0) is None  # nothing new within microseconds
        time.sleep(10 / RATE)  # ~10 scans arrive unpolled
        newest = src.latest()
        got = src.poll(0.0)
        assert got is not None and got.index >= newest.index
        s = src.stats()
        assert s.superseded >= 5 and s.delivered == 2 and s.received >= s.delivered + s.superseded - 1
        assert s.lost == 0 and s.rejected == 0 and s.reconnects == 0


def test_times_are_on_the_loop_clock_with_the_device_stamp_kept(server):
    t0 = time.monotonic()

    def clock() -> float:
        return time.monotonic() - t0 + 1000.0  # a loop clock with another origin

    with TimScanSource(address(server), "TiM571", clock=clock, stale_after=1.0) as src:
        samples = []
        while len(samples) < 20:
            s = src.poll(clock())
            if s is not None:
                samples.append(s)
            time.sleep(0.002)
        times = np.array([s.time for s in samples])
        dev = np.array([s.device_time for s in samples])
        rec = np.array([s.received for s in samples])
        idx = np.array([s.index for s in samples])
        assert (np.diff(idx) >= 1).all()
        # device stamps advance by whole scan periods of the device's schedule
        np.testing.assert_allclose(np.diff(dev) / np.diff(idx), 1.0 / RATE, atol=1e-5)
        assert (times <= rec + 1e-12).all() and (times > 999.0).all()  # loop clock, never after arrival
        lat = rec - times
        assert np.median(lat) < 0.05  # loopback: the server's telegram build and the hop
        p50 = src.stats().latency_ms_p50
        assert p50 is not None and 0.0 <= p50 < 50.0
        assert not is_stale(src, clock())


def test_a_device_with_another_beam_layout_is_refused_and_left_closed():
    with TimServer(Ramp(271), port=0, n_beams=271, scan_rate_hz=RATE) as srv:
        with pytest.raises(ConfigurationError, match=r"'TiM571' sends 811 beams.*TiM551\) sends 271 beams at 1 deg"):
            TimScanSource(address(srv), "TiM571")
        settle(lambda: srv.client_count, lambda n: n == 0, timeout=5)
        with TimScanSource(address(srv), "TiM551") as src:  # the right model opens
            assert src.angles.shape == (271,)
            assert src.angles[1] - src.angles[0] == pytest.approx(math.radians(1.0))


def test_check_layout_names_an_unknown_model(server):
    with pytest.raises(ConfigurationError, match="one of TiM551, TiM561, TiM571"):
        TimScanSource(address(server), "LMS111")
    with pytest.raises(ConfigurationError, match="one of TiM551"):
        check_layout("TiM999", None, "tim://x:1")  # type: ignore[arg-type]


def test_an_unreachable_scanner_is_a_connection_error_naming_it():
    with TimServer(Ramp(), port=0) as srv:
        host, port = srv.address
    with pytest.raises(DeviceConnectionError, match=rf"scanner at tim://127.0.0.1:{port}: cannot connect"):
        TimScanSource(DeviceAddress("tim", host, port), "TiM571", connect_timeout=1.0)


def test_a_wrong_address_kind_is_a_configuration_error():
    with pytest.raises(ConfigurationError, match="needs a tim:// address"):
        TimScanSource(DeviceAddress("kst", "127.0.0.1", 2112))


def test_a_stream_that_breaks_goes_stale_then_resumes_after_reconnecting():
    first = TimServer(Ramp(), port=0, scan_rate_hz=RATE).start()
    port = first.address[1]
    src = TimScanSource(DeviceAddress("tim", "127.0.0.1", port), "TiM571", stale_after=0.2)
    try:
        before = settle(lambda: src.poll(time.monotonic()), lambda s: s is not None, timeout=10)
        first.stop()  # the device goes away: connection closed
        settle(lambda: is_stale(src, time.monotonic()), bool, timeout=5)
        with TimServer(Ramp(), port=port, scan_rate_hz=RATE) as second:  # and comes back on the same port
            fresh = settle(lambda: src.poll(time.monotonic()), lambda s: s is not None, timeout=10)
            assert fresh.index > before.index and fresh.received > before.received + 0.2  # after the outage
            assert not is_stale(src, time.monotonic())
            assert src.stats().reconnects >= 1 and src.stats().last_error
            assert second.client_count == 1
    finally:
        src.close()
        first.stop()
    src.close()  # idempotent
    assert not src.running
