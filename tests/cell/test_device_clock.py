"""DeviceClock: a device's stamps on the loop clock from the smallest observed delay, counters unwrapped."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.cell.device_clock import DeviceClock
from safecobot.cell.source_stats import LatencyLog, SourceStats
from safecobot.errors import ConfigurationError


def test_the_offset_is_the_smallest_delay_and_queueing_shows_as_latency():
    rng = np.random.default_rng(7)
    clock = DeviceClock(window=32)
    offset, base_delay = 1234.5, 0.0004  # loop clock - device clock; the link's smallest delay
    lat = []
    for k in range(200):
        dev = 0.01 * k
        delay = base_delay + (0.02 if k % 50 == 10 else rng.uniform(0.0, 0.002))  # jitter, now and then a queue
        received = dev + offset + delay
        t = clock.stamp(dev, received)
        lat.append(received - t)
    lat = np.array(lat[40:])
    assert clock.offset == pytest.approx(offset + base_delay, abs=2e-4)
    assert lat.min() >= 0.0 and np.median(lat) < 0.0015
    assert lat.max() == pytest.approx(0.02, abs=0.002)  # the queued sample is seen as 20 ms late


def test_the_devices_own_processing_delay_stays_latency():
    clock = DeviceClock()
    for k in range(10):
        end, sent = 0.1 * k, 0.1 * k + 0.003  # the device sends 3 ms after the scan ended
        t = clock.stamp(end, 50.0 + sent + 0.0001, sent)
    assert 50.0 + 0.9 + 0.003 + 0.0001 - t == pytest.approx(0.003, abs=1e-9)


def test_the_window_follows_a_drifting_device():
    clock = DeviceClock(window=16)
    for k in range(400):  # the device runs 1 % slow: its seconds are longer than the loop's
        loop = 0.01 * k
        lat = loop - clock.stamp(loop * 0.99, loop)
    assert 0.0 <= lat < 16 * 0.01 * 0.01 + 1e-9  # bounded by the drift over the window


def test_a_wrapping_counter_is_unwrapped():
    wrap = 2.0**32 * 1e-6
    clock = DeviceClock(wrap=wrap)
    raw = [wrap - 0.2, wrap - 0.1, 0.0, 0.1]
    assert np.allclose([clock.unwrap(r) for r in raw], [wrap - 0.2, wrap - 0.1, wrap, wrap + 0.1])
    assert DeviceClock().unwrap(5.0) == 5.0 and DeviceClock().offset is None


def test_bad_settings():
    with pytest.raises(ConfigurationError, match="window must be an int >= 1"):
        DeviceClock(window=0)
    with pytest.raises(ConfigurationError, match="wrap must be a finite period"):
        DeviceClock(wrap=-1.0)


def test_latency_log_and_stats():
    log = LatencyLog(window=3)
    assert log.percentile_ms(50) is None
    for v in (0.001, 0.002, 0.003, 0.004, float("nan")):
        log.add(v)
    assert log.percentile_ms(50) == pytest.approx(3.0)  # the newest three, the NaN left out
    s = SourceStats(1, 1, 0, 0, 0, 0, 0, 3.0, 4.0)
    assert s.as_dict()["latency_ms_p99"] == 4.0 and s.as_dict()["last_error"] == ""
