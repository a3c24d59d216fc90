"""ImuStreamSource against a real ImuSender over loopback: the mapping, row order, timing, staleness."""

from __future__ import annotations

import time

import numpy as np
import pytest

from safecobot.cell import ImuSource, is_stale
from safecobot.cell.addresses import DeviceAddress
from safecobot.cell.imu_source import DEFAULT_MAPPING, IMU_SEGMENTS, ImuStreamSource, checked_mapping
from safecobot.errors import ConfigurationError
from safecobot.interfaces.imu import ImuSender
from safecobot.sim import IMU_SITES
from waiting import settle

pytestmark = pytest.mark.sockets


def quat_about_z(angle: float) -> np.ndarray:
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


@pytest.fixture
def source():
    with ImuStreamSource(DeviceAddress("udp", "127.0.0.1", 0), stale_after=0.5) as src:  # port 0: any free one
        yield src


def sender_to(src, ids=None) -> ImuSender:
    return ImuSender("127.0.0.1", src.port, sensor_ids=ids)


def test_segments_are_the_perceptions_rows():
    assert tuple(site.removeprefix("imu_") for site, _ in IMU_SITES) == IMU_SEGMENTS
    assert DEFAULT_MAPPING == (
        ("chest", 1),
        ("upper_arm_left", 2),
        ("forearm_left", 3),
        ("upper_arm_right", 4),
        ("forearm_right", 5),
    )


def test_rows_follow_the_segments_whatever_the_sensors_are_called():
    # a real bridge names its sensors itself; the cell maps ids to segments
    ids = {"imu_a": 17, "imu_b": 3, "imu_c": 9, "imu_d": 40, "imu_e": 2}
    mapping = {"chest": 9, "upper_arm_left": 2, "forearm_left": 40, "upper_arm_right": 17, "forearm_right": 3}
    with ImuStreamSource(DeviceAddress("udp", "127.0.0.1", 0), mapping, stale_after=1.0) as src:
        assert isinstance(src, ImuSource) and src.names == IMU_SEGMENTS and src.sensor_ids == (9, 2, 40, 17, 3)
        angle = {name: 0.1 * (i + 1) for i, name in enumerate(ids)}
        with sender_to(src, ids) as tx:
            for _ in range(3):
                tx.send(list(ids), [quat_about_z(angle[n]) for n in ids], time.monotonic())
                time.sleep(0.01)
        s = settle(lambda: src.latest(), lambda s: s is not None and s.index >= 0, timeout=5)
        by_id = {sid: name for name, sid in ids.items()}
        want = np.array([quat_about_z(angle[by_id[sid]]) for sid in src.sensor_ids])
        np.testing.assert_allclose(s.quat_wxyz, want, atol=1e-12)
        assert s.quat_wxyz.shape == (5, 4) and not s.quat_wxyz.flags.writeable


def test_no_set_until_every_segment_has_sent(source):
    with sender_to(source) as tx:
        tx.send(["chest", "upper_arm_left"], [quat_about_z(0.0)] * 2, 0.0)
        time.sleep(0.05)
        assert source.poll(0.0) is None and source.latest() is None and is_stale(source, time.monotonic())
        tx.send(["forearm_left", "upper_arm_right", "forearm_right"], [quat_about_z(0.0)] * 3, 0.0)
        s = settle(lambda: source.poll(time.monotonic()), lambda s: s is not None, timeout=5)
        assert s.index == 0 and source.poll(time.monotonic()) is None  # handed over once


def test_times_map_each_sensors_clock_onto_the_loop_clock(source):
    names = list(IMU_SEGMENTS)
    t_dev0 = 500.0  # the sensors' own clock starts elsewhere
    got = []
    with sender_to(source) as tx:
        t0 = time.monotonic()
        for k in range(40):
            tx.send(names, [quat_about_z(0.01 * k)] * 5, t_dev0 + (time.monotonic() - t0))
            time.sleep(0.01)
            s = source.poll(time.monotonic())
            if s is not None:
                got.append(s)
    assert len(got) >= 20
    rec = np.array([s.received for s in got])
    t = np.array([s.time for s in got])
    dev = np.array([s.device_time for s in got])
    assert (t <= rec + 1e-12).all() and np.median(rec - t) < 0.01
    # device stamps and loop times advance together (one offset), 10 ms apart
    np.testing.assert_allclose(np.diff(t), np.diff(dev), atol=2e-3)
    assert (dev >= t_dev0).all()
    st = source.stats()
    assert st.received >= 5 * 20 and st.lost == 0 and st.rejected == 0 and st.latency_ms_p50 < 10.0


def test_one_sensor_that_stops_makes_the_set_stale(source):
    names = list(IMU_SEGMENTS)
    with sender_to(source) as tx:
        t0 = time.monotonic()
        for _ in range(5):
            tx.send(names, [quat_about_z(0.0)] * 5, time.monotonic() - t0)
            time.sleep(0.01)
        settle(lambda: source.poll(time.monotonic()), lambda s: s is not None, timeout=5)
        assert not is_stale(source, time.monotonic())
        end = time.monotonic() + 0.8
        while time.monotonic() < end:  # the chest IMU is silent from now on
            tx.send(names[1:], [quat_about_z(0.0)] * 4, time.monotonic() - t0)
            time.sleep(0.01)
            source.poll(time.monotonic())
        s = source.latest()
        assert time.monotonic() - s.time > source.stale_after and is_stale(source, time.monotonic())


def test_bad_mappings_name_the_segment_or_id():
    with pytest.raises(ConfigurationError, match="unknown body segment 'head'"):
        checked_mapping({"head": 1})
    with pytest.raises(ConfigurationError, match="no sensor id for forearm_left, upper_arm_right, forearm_right"):
        checked_mapping({"chest": 1, "upper_arm_left": 2})
    with pytest.raises(ConfigurationError, match="sensor id 2 is worn on two segments"):
        checked_mapping(dict(DEFAULT_MAPPING) | {"chest": 2})
    with pytest.raises(ConfigurationError, match=r"must be an int in 0\.\.65535, got 70000"):
        checked_mapping(dict(DEFAULT_MAPPING) | {"chest": 70000})
    assert checked_mapping(()) == DEFAULT_MAPPING
    assert checked_mapping(dict(reversed(DEFAULT_MAPPING))) == DEFAULT_MAPPING


def test_a_port_in_use_is_refused(source):
    with pytest.raises(ConfigurationError, match="in use"):
        ImuStreamSource(DeviceAddress("udp", "127.0.0.1", source.port))
    with pytest.raises(ConfigurationError, match="needs a udp:// address"):
        ImuStreamSource(DeviceAddress("tim", "127.0.0.1", 5005))
    source.close()
    source.close()  # idempotent
