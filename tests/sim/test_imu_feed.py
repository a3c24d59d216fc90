"""The twin-fed IMU stream: five IMUs at 100 Hz over real UDP on 127.0.0.1, with and without link faults."""

from collections import defaultdict

import numpy as np
import pytest

import safecobot as sc
from oracles import expected_counters
from safecobot.errors import ConfigurationError, InputTypeError, InputValueError
from safecobot.interfaces.imu import THESIS_SENSOR_IDS, Frame, ImuReceiver, ImuSender
from safecobot.sim import ImuSet, TwinRobot
from safecobot.sim.imu_feed import ImuFeed, LinkFaults, stream_cell, walking_coworker

NAMES = tuple(THESIS_SENSOR_IDS)


@pytest.mark.slow
@pytest.mark.sockets
def test_twin_stream_end_to_end():
    """One second of the walking-coworker cell in real time: 5 x 100 samples, bit for bit."""
    with ImuReceiver(expected=NAMES) as rx, ImuSender("127.0.0.1", rx.port) as tx:
        rx.start()
        run = stream_cell(tx, 1.0, seed=3)
        got = []
        while len(got) < 500:
            more = rx.wait(1.0)
            assert more, f"only {len(got)} of 500 samples arrived"
            got += more
        stats = rx.all_stats()
    assert len(run.readings) == 100 and run.pacing.cycles == 100
    assert [r.time for r in run.readings] == pytest.approx(0.01 * np.arange(100), abs=1e-9)
    assert set(stats) == set(NAMES)
    for k, name in enumerate(NAMES):
        s = stats[name]
        assert (s.sensor_id, s.received, s.lost, s.reordered, s.duplicates) == (k + 1, 100, 0, 0, 0)
        mine = [g for g in got if g.sample.name == name]
        assert [g.sample.sequence for g in mine] == list(range(100))
        for g, reading in zip(mine, run.readings):
            assert g.sample.quat_wxyz.tobytes() == reading.quat_wxyz[k].tobytes()  # float64, bit for bit
            assert g.sample.sensor_time == reading.time and g.sample.frame is Frame.SENSOR_REFERENCE
        t = np.array([g.receive_time for g in mine])
        rate = 99 / (t[-1] - t[0])
        assert 75.0 < rate < 110.0, f"{name}: {rate:.1f} Hz"
    # the coworker walks: the chest orientation changes over the second
    q = np.array([r.quat_wxyz[0] for r in run.readings])
    assert np.degrees(2 * np.arccos(min(1.0, abs(q[0] @ q[-1])))) > 1.0


@pytest.mark.sockets
def test_injected_faults_are_detected_exactly():
    """Seeded drops, duplicates and hold-backs on the link; the receiver's counters equal the feed's log."""
    faults = LinkFaults(drop=0.1, duplicate=0.05, reorder=0.1, reorder_by=2, seed=11)
    with ImuReceiver() as rx, ImuSender("127.0.0.1", rx.port) as tx:
        got = []
        run = stream_cell(tx, 2.0, faults=faults, realtime=False, on_reading=lambda r: got.extend(rx.poll()))
        while more := rx.wait(0.05):  # the held-back tail flushed at the end
            got += more
        stats = rx.all_stats()
    log = run.log
    assert len(log.dropped) > 40 and len(log.duplicated) > 10 and len(log.reordered) > 40 and not log.failed
    per_sensor = defaultdict(list)
    for name, seq in log.sent:
        per_sensor[name].append(seq)
    for name in NAMES:
        s = stats[name]
        assert (s.received, s.lost, s.reordered, s.duplicates) == expected_counters(per_sensor[name])
        assert s.reordered == sum(n == name for n, _ in log.reordered)
        assert s.duplicates == sum(n == name for n, _ in log.duplicated)
        dropped = {q for n, q in log.dropped if n == name}
        first, last = per_sensor[name][0], max(per_sensor[name])
        assert s.lost == len({q for q in dropped if first < q < last})
        assert s.received == 200 - len(dropped)
        assert s.latest.sequence == last
    late = {(g.sample.name, g.sample.sequence) for g in got if g.late}
    assert late == set(log.reordered)


@pytest.mark.sockets
def test_latency_injection():
    faults = LinkFaults(latency=0.03)
    with ImuReceiver() as rx, ImuSender("127.0.0.1", rx.port, batch=True) as tx:
        rx.start()
        run = stream_cell(tx, 0.3, faults=faults)
        got = rx.wait(1.0)
        while len(got) < 150:
            more = rx.wait(1.0)
            assert more
            got += more
    lat = np.array([g.latency for g in got])
    assert run.log.datagrams == 30 and lat.min() >= 0.03 and np.median(lat) < 0.03 + 0.03
    assert all(s.received == 30 and s.lost == 0 for s in rx.all_stats().values())


@pytest.mark.sockets
def test_feed_checks_its_parts():
    twin = TwinRobot(sc.robots.iiwa14(), coworker=walking_coworker(5.0))
    imus = ImuSet(twin.mj)
    with ImuSender("127.0.0.1", 9, sensor_ids={"chest": 1}) as tx:
        with pytest.raises(ConfigurationError, match=r"no sensor id for IMU.*upper_arm_left"):
            ImuFeed(imus, tx)
        with pytest.raises(InputTypeError):
            ImuFeed(imus, "tx")
    for bad, what in (
        (dict(drop=1.5), "drop must be a probability"),
        (dict(reorder_by=0), "reorder_by must be an int >= 1"),
        (dict(latency=-1.0), "latency must be a finite number >= 0 s"),
        (dict(duplicate=float("nan")), "duplicate must be a probability"),
        (dict(reorder=True), "reorder must be a probability"),
    ):
        with pytest.raises(ConfigurationError, match=what):
            LinkFaults(**bad)
    with pytest.raises(InputValueError, match="duration must be > 0 s"), ImuSender("127.0.0.1", 9) as tx:
        stream_cell(tx, 0.0)
