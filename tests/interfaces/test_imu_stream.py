"""IMU stream: wire format, sequence bookkeeping, sender and receiver over real UDP on 127.0.0.1."""

import errno
import logging
import math
import socket
import struct
import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oracles import expected_counters
from safecobot.errors import (
    ConfigurationError,
    ImuSendError,
    ImuStreamError,
    InputShapeError,
    InputTypeError,
    NonFiniteError,
    ProtocolError,
    StaleSampleError,
)
from safecobot.interfaces.imu import (
    HEADER_SIZE,
    MAGIC,
    MAX_DATAGRAM_SIZE,
    RECORD_SIZE,
    THESIS_SENSOR_IDS,
    Arrival,
    Frame,
    ImuReceiver,
    ImuSample,
    ImuSender,
    SequenceTracker,
    canonical_quat_wxyz,
    decode_datagram,
    encode_datagram,
    encode_sample,
    sequence_delta,
)

NAMES = tuple(THESIS_SENSOR_IDS)  # chest, upper_arm_left, forearm_left, upper_arm_right, forearm_right
M = 1 << 32


def unit(q):
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def sample(name="chest", seq=0, t=0.25, q=(1.0, 0.0, 0.0, 0.0), **kw):
    return ImuSample(THESIS_SENSOR_IDS.get(name, 9), name, seq, t, q, **kw)


def full_sample():
    return sample(
        "forearm_left",
        7,
        1.5,
        unit([0.3, -0.2, 0.9, 0.1]),
        frame=Frame.ENU,
        acc=(0.1, -0.2, 9.81),
        gyro=(0.01, 0.02, -0.03),
    )


def collect(rx, deadline_s=2.0, until=lambda rx: False):
    """Poll until ``until(rx)`` or the deadline; returns every sample received."""
    out, end = [], time.monotonic() + deadline_s
    while time.monotonic() < end:
        out += rx.wait(0.02)
        if until(rx):
            break
    return out


@pytest.fixture
def link():
    """A receiver on an ephemeral loopback port and a sender aimed at it."""
    with ImuReceiver("127.0.0.1", 0, expected=NAMES) as rx, ImuSender("127.0.0.1", rx.port) as tx:
        yield tx, rx


# ====================================================================== wire format
def test_layout_byte_by_byte():
    """The documented layout (docs/imu-stream.md), packed by hand, equals the encoder's output."""
    s = full_sample()
    got = encode_sample(s, session=0xA1B2C3D4, send_time=1234.5)
    want = (
        b"SCIM"
        + bytes([1, 1])
        + b"\x00\x00"
        + struct.pack("<I", 0xA1B2C3D4)
        + struct.pack("<d", 1234.5)
        + struct.pack("<H", 3)
        + bytes([0x03, 1])
        + struct.pack("<I", 7)
        + b"forearm_left\0\0\0\0"
        + struct.pack("<d", 1.5)
        + struct.pack("<4d", *s.quat_wxyz)
        + struct.pack("<3d", 0.1, -0.2, 9.81)
        + struct.pack("<3d", 0.01, 0.02, -0.03)
    )
    assert got == want
    assert (MAGIC, HEADER_SIZE, RECORD_SIZE, len(got)) == (b"SCIM", 20, 64, 20 + 112)
    assert len(encode_sample(sample())) == 84 and len(encode_sample(sample(acc=(0, 0, 9.8)))) == 108


@settings(max_examples=200, deadline=None)
@given(
    sid=st.integers(0, 0xFFFF),
    name=st.text("abcXYZ019_.-", min_size=1, max_size=16),
    seq=st.integers(0, M - 1),
    t=st.floats(allow_nan=False, allow_infinity=False),
    q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1),
    frame=st.sampled_from(list(Frame)),
    has_acc=st.booleans(),
    has_gyro=st.booleans(),
    session=st.integers(0, M - 1),
    send_time=st.floats(0, 2e9),
)
def test_round_trip(sid, name, seq, t, q, frame, has_acc, has_gyro, session, send_time):
    acc = (0.5, -9.81, 1e-3) if has_acc else None
    gyro = (-3.0, 0.0, 2.5) if has_gyro else None
    s = ImuSample(sid, name, seq, t, unit(q), frame, acc, gyro)
    d = decode_datagram(encode_sample(s, session=session, send_time=send_time))
    (r,) = d.samples
    assert (d.session, d.send_time) == (session, send_time)
    assert (r.sensor_id, r.name, r.sequence, r.sensor_time, r.frame) == (sid, name, seq, t, frame)
    assert r.quat_wxyz.tobytes() == s.quat_wxyz.tobytes()  # bit for bit
    assert (r.acc is None) == (not has_acc) and (r.gyro is None) == (not has_gyro)
    if has_acc:
        assert r.acc.tolist() == list(acc)
    if has_gyro:
        assert r.gyro.tolist() == list(gyro)


@settings(max_examples=200, deadline=None)
@given(q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1))
def test_canonical_quaternion(q):
    u = np.asarray(q) / np.linalg.norm(q)  # unit to float64 rounding: passed on bit for bit (sign aside)
    c = canonical_quat_wxyz(u)
    assert c[0] >= 0.0 and not c.flags.writeable
    assert c.tobytes() == (u if u[0] >= 0 else -u).tobytes()
    scaled = canonical_quat_wxyz(u * (1 + 5e-4))  # within the tolerance: normalised
    assert abs(np.linalg.norm(scaled) - 1.0) < 1e-15 and np.allclose(scaled, c, atol=1e-15)  # a few ulp of 1


def test_float32_and_1q14_sources_are_accepted():
    q = unit([0.7, 0.1, -0.6, 0.3])
    q14 = np.round(q * 16384).astype(np.int16) / 16384.0  # BNO055 registers: 1 unit = 2**14 LSB
    for raw in (q.astype(np.float32), q14):
        s = sample(q=raw)
        assert abs(np.linalg.norm(s.quat_wxyz) - 1.0) < 1e-15
        assert np.allclose(s.quat_wxyz, q, atol=2e-4)


def test_batch_round_trip():
    samples = [sample(n, 40 + i, 3.0, unit([1, i, 0, 0])) for i, n in enumerate(NAMES)]
    d = decode_datagram(encode_datagram(samples, session=5))
    assert [(s.name, s.sensor_id, s.sequence) for s in d.samples] == [(n, i + 1, 40 + i) for i, n in enumerate(NAMES)]
    assert all(np.array_equal(a.quat_wxyz, b.quat_wxyz) for a, b in zip(d.samples, samples))


def test_batch_limits():
    full = dict(acc=(0, 0, 9.8), gyro=(0, 0, 0))
    twelve = [sample(f"s{i}", q=(1, 0, 0, 0), **full) for i in range(12)]
    twelve = [ImuSample(i, s.name, 0, 0.0, s.quat_wxyz, acc=s.acc, gyro=s.gyro) for i, s in enumerate(twelve)]
    assert len(encode_datagram(twelve)) == 20 + 12 * 112 <= MAX_DATAGRAM_SIZE
    with pytest.raises(ImuStreamError, match="1472-byte"):
        encode_datagram(twelve + [ImuSample(99, "s99", 0, 0.0, (1, 0, 0, 0), **full)])
    with pytest.raises(ImuStreamError, match="at least one"):
        encode_datagram([])
    with pytest.raises(ImuStreamError, match="repeat"):
        encode_datagram([sample(), sample(seq=1)])


@pytest.mark.parametrize(
    "make",
    [lambda: encode_sample(full_sample()), lambda: encode_datagram([full_sample(), sample()])],
    ids=["one", "batch"],
)
def test_truncated_at_every_length(make):
    data = make()
    decode_datagram(data)
    for n in range(len(data)):
        with pytest.raises(ImuStreamError):
            decode_datagram(data[:n])
    with pytest.raises(ImuStreamError, match="trailing"):
        decode_datagram(data + b"\0")


def _patched(fmt, offset, *values, base=None):
    data = bytearray(encode_sample(full_sample()) if base is None else base)
    struct.pack_into(fmt, data, offset, *values)
    return bytes(data)


R = HEADER_SIZE  # first record
BAD = {
    "magic": (_patched("<4s", 0, b"SCIX"), "magic"),
    "version 0": (_patched("<B", 4, 0), "version"),
    "version 2": (_patched("<B", 4, 2), "version"),
    "no records": (_patched("<B", 5, 0), "0 records"),
    "more records than bytes": (_patched("<B", 5, 2), "cut short"),
    "reserved": (_patched("<H", 6, 1), "reserved"),
    "send time NaN": (_patched("<d", 12, math.nan), "send time"),
    "unknown flags": (_patched("<B", R + 2, 0x07), "flag"),
    "flags claim less": (_patched("<B", R + 2, 0x01), "trailing"),
    "unknown frame": (_patched("<B", R + 3, 9), "frame"),
    "name not ascii": (_patched("<16s", R + 8, "brust\xe9".encode("latin-1")), "name"),
    "name bad char": (_patched("<16s", R + 8, b"chest arm"), "name"),
    "name empty": (_patched("<16s", R + 8, b""), "name"),
    "name junk after NUL": (_patched("<16s", R + 8, b"chest\0x"), "NUL"),
    "sensor time inf": (_patched("<d", R + 24, math.inf), "sensor time"),
    "zero quaternion": (_patched("<4d", R + 32, 0.0, 0.0, 0.0, 0.0), "norm 0"),
    "quaternion norm 1.1": (_patched("<4d", R + 32, 1.1, 0.0, 0.0, 0.0), "norm 1.1"),
    "acc NaN": (_patched("<d", R + 72, math.nan), "accelerometer"),
    "gyro -inf": (_patched("<d", R + 88 + 16, -math.inf), "gyro"),
    "oversized": (b"SCIM\x01\x01\x00\x00" + bytes(12) + bytes(MAX_DATAGRAM_SIZE), "exceeds"),
    "repeated sensor": (
        _patched("<16s", R + 64 + 8, b"chest", base=encode_datagram([sample(), sample("forearm_left")])),
        "repeat",
    ),
    "empty": (b"", "shorter"),
}
BAD.update(
    {f"quaternion {c} NaN": (_patched("<d", R + 32 + 8 * i, math.nan), "not finite") for i, c in enumerate("wxyz")}
)


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_malformed_datagrams_raise_typed_errors(case):
    data, words = BAD[case]
    with pytest.raises(ImuStreamError, match=words) as info:
        decode_datagram(data)
    assert isinstance(info.value, ProtocolError) and isinstance(info.value, ValueError)


def test_decode_rejects_non_bytes():
    with pytest.raises(InputTypeError):
        decode_datagram("SCIM")


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 131), st.integers(0, 255)), min_size=1, max_size=6))
def test_corrupted_bytes_never_give_nan(flips):
    data = bytearray(encode_sample(full_sample()))
    for pos, value in flips:
        data[pos] = value
    try:
        d = decode_datagram(bytes(data))
    except ImuStreamError:
        return
    for s in d.samples:
        assert np.isfinite(s.quat_wxyz).all() and s.quat_wxyz[0] >= 0 and abs(np.linalg.norm(s.quat_wxyz) - 1) < 1e-15
        assert math.isfinite(s.sensor_time) and math.isfinite(d.send_time)
        assert all(v is None or np.isfinite(v).all() for v in (s.acc, s.gyro))


def test_sample_validation():
    with pytest.raises(NonFiniteError):
        sample(q=(math.nan, 0, 0, 1))
    with pytest.raises(NonFiniteError):
        sample(t=math.inf)
    with pytest.raises(InputShapeError):
        sample(q=(1, 0, 0))
    with pytest.raises(InputShapeError):
        sample(acc=(0, 0))
    with pytest.raises(ImuStreamError, match="norm 0"):
        sample(q=(0, 0, 0, 0))
    with pytest.raises(ImuStreamError, match="norm 2"):
        sample(q=(2, 0, 0, 0))
    with pytest.raises(ImuStreamError, match="sequence number"):
        sample(seq=M)
    with pytest.raises(ImuStreamError, match="sensor id"):
        ImuSample(70000, "chest", 0, 0.0, (1, 0, 0, 0))
    with pytest.raises(InputTypeError):
        ImuSample(True, "chest", 0, 0.0, (1, 0, 0, 0))
    with pytest.raises(InputTypeError):
        sample(q=("1", 0, 0, 0))
    for bad in ("", "a" * 17, "chest arm", "brust\u00e9"):
        with pytest.raises(ImuStreamError, match="name"):
            sample(bad)
    with pytest.raises(ImuStreamError, match="frame"):
        sample(frame=7)
    s = sample(q=(-0.5, 0.5, 0.5, 0.5))
    assert s.quat_wxyz.tolist() == [0.5, -0.5, -0.5, -0.5]  # w >= 0 hemisphere


# ====================================================================== sequence numbers
def test_sequence_delta_wraps():
    assert sequence_delta(0, M - 1) == 1 and sequence_delta(M - 1, 0) == -1
    assert sequence_delta(5, 5) == 0 and sequence_delta(2, M - 3) == 5
    assert sequence_delta(M // 2 - 1, 0) == M // 2 - 1 and sequence_delta(M // 2, 0) == -(M // 2)


@settings(max_examples=300, deadline=None)
@given(
    start=st.integers(M - 300, M - 1) | st.integers(0, 1000),
    n=st.integers(1, 200),
    p_loss=st.sampled_from([0.0, 0.1, 0.5]),
    seed=st.integers(0, 2**32 - 1),
)
def test_tracker_matches_reference(start, n, p_loss, seed):
    """Random loss, duplication and local reordering of a stream that may cross the wrap."""
    rng = np.random.default_rng(seed)
    arrivals = [start + i for i in range(n) if rng.random() >= p_loss] or [start]
    arrivals += list(rng.choice(arrivals, size=rng.integers(0, 10)))  # duplicates
    late = rng.random(len(arrivals)) * rng.choice([0, 3, 30])  # each one late by up to 30 places
    arrivals = [int(arrivals[i]) for i in np.argsort(np.arange(len(arrivals)) + late, kind="stable")]
    tr = SequenceTracker()
    for u in arrivals:
        tr.observe(7, u % M)
    assert (tr.received, tr.lost, tr.reordered, tr.duplicates) == expected_counters(arrivals)
    assert tr.newest == max(arrivals) % M


def test_tracker_outcomes_and_restart():
    tr = SequenceTracker(window=16)
    out = [tr.observe(1, s) for s in (M - 2, M - 1, 2, 0, 0, 1, M - 1)]
    assert out == [
        Arrival.FIRST,
        Arrival.NEWER,
        Arrival.NEWER,
        Arrival.LATE,
        Arrival.DUPLICATE,
        Arrival.LATE,
        Arrival.DUPLICATE,
    ]
    assert (tr.received, tr.lost, tr.reordered, tr.duplicates) == (5, 0, 2, 2)
    assert tr.observe(2, 0) is Arrival.FIRST and tr.restarts == 1 and tr.newest == 0  # a new sender session
    assert tr.observe(2, 100) is Arrival.NEWER and tr.lost == 99
    assert tr.observe(2, 50) is Arrival.LATE and tr.lost == 99  # beyond the window: counted late, lost kept


# ====================================================================== sender and receiver on loopback
@pytest.mark.sockets
def test_reading_over_loopback(link):
    tx, rx = link
    assert rx.port > 0 and rx.address[0] == "127.0.0.1"
    q = np.array([unit([1, i, -i, 0.5]) for i in range(5)])
    reading = SimpleNamespace(names=NAMES, quat_wxyz=q, time=12.34)
    assert tx.send_reading(reading) == 5 and tx.datagrams_sent == 5
    got = collect(rx, until=lambda r: len(r.sensors) == 5)
    assert [(g.sample.name, g.sample.sensor_id, g.sample.sequence) for g in got] == [
        (n, i + 1, 0) for i, n in enumerate(NAMES)
    ]
    for g, qi in zip(got, q):
        assert g.sample.quat_wxyz.tobytes() == qi.tobytes()
        assert g.sample.sensor_time == 12.34 and g.sample.frame is Frame.SENSOR_REFERENCE and not g.late
        assert 0.0 <= g.latency < 1.0 and g.session == tx.session
    st_ = rx.stats("forearm_left")
    assert rx.stats(3).name == "forearm_left" and (st_.received, st_.lost) == (1, 0)
    assert tx.send_reading(reading) == 5 and tx.next_sequence("chest") == 2


@pytest.mark.sockets
def test_batched_datagram(link):
    _, rx = link
    with ImuSender("127.0.0.1", rx.port, batch=True) as tx:
        q = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
        assert tx.send(NAMES, q, 1.0, acc=np.tile([0, 0, 9.81], (5, 1))) == 1
        got = collect(rx, until=lambda r: len(r.sensors) == 5)
    assert len(got) == 5 and rx.datagrams == 1
    assert all(g.sample.acc.tolist() == [0, 0, 9.81] and g.sample.gyro is None for g in got)


def _send(tx, datagrams, order):
    for i in order:
        assert tx.transmit(datagrams[i])


@pytest.mark.sockets
def test_loss_reordering_duplicates_exact(link):
    """Faults injected by hand between the real sender and receiver: the counters match exactly."""
    tx, rx = link
    d = [tx.pack(("chest",), [unit([1, 0, 0, 0.01 * i])], 0.01 * i)[0] for i in range(40)]
    assert [x.samples for x in d[:2]] == [(("chest", 0),), (("chest", 1),)]
    dropped = {3, 4, 17, 30}
    order = [i for i in range(40) if i not in dropped]
    order.remove(10), order.insert(order.index(13) + 1, 10)  # 10 arrives after 11, 12, 13
    order.remove(25), order.insert(order.index(26) + 1, 25)  # 25 after 26
    order.insert(order.index(20) + 1, 20)  # 20 twice
    order.insert(order.index(26) + 1, 5)  # an old one repeated later
    _send(tx, d, order)
    got = collect(rx, until=lambda r: r.stats("chest") and r.stats("chest").latest.sequence == 39)
    s = rx.stats("chest")
    assert (s.received, s.lost, s.reordered, s.duplicates) == (36, 4, 2, 2)
    assert [g.sample.sequence for g in got if g.late] == [10, 25]
    assert len(got) == 36 and s.latest.sequence == 39


@pytest.mark.sockets
def test_latest_is_by_sequence_not_arrival(link):
    tx, rx = link
    d = [tx.pack(("chest",), [unit([1, 0, 0.1 * i, 0])], float(i))[0] for i in range(3)]
    _send(tx, d, [0, 2, 1])
    got = collect(rx, until=lambda r: r.stats("chest") and r.stats("chest").received == 3)
    assert [(g.sample.sequence, g.late) for g in got] == [(0, False), (2, False), (1, True)]
    latest = rx.latest("chest")
    assert latest.sequence == 2 and latest.sensor_time == 2.0
    assert rx.stats("chest").receive_time == got[1].receive_time  # the late one did not refresh it


@pytest.mark.sockets
def test_sequence_wrap_over_loopback(link):
    _, rx = link
    with ImuSender("127.0.0.1", rx.port, first_sequence=M - 3) as tx:
        d = [tx.pack(("upper_arm_right",), [(1, 0, 0, 0)], 0.01 * i)[0] for i in range(8)]
        seqs = [x.samples[0][1] for x in d]
        assert seqs == [M - 3, M - 2, M - 1, 0, 1, 2, 3, 4]
        _send(tx, d, [0, 1, 4, 3, 6, 7])  # M-1 and 2 lost, 0 after 1
        collect(rx, until=lambda r: r.stats(4) and r.stats(4).received == 6)
    s = rx.stats("upper_arm_right")
    assert (s.received, s.lost, s.reordered, s.duplicates) == (6, 2, 1, 0) and s.latest.sequence == 4


@pytest.mark.sockets
def test_sender_restart_is_a_new_session(link):
    tx, rx = link
    for i in range(50):
        tx.send_sample("chest", (1, 0, 0, 0), 0.01 * i)
    collect(rx, until=lambda r: r.stats(1) and r.stats(1).received == 50)
    with ImuSender("127.0.0.1", rx.port) as again:  # restarted bridge: numbering from 0 again
        assert again.session != tx.session
        again.send_sample("chest", (0, 1, 0, 0), 100.0)
        collect(rx, until=lambda r: r.stats(1).received == 51)
    s = rx.stats("chest")
    assert (s.restarts, s.latest.sequence, s.latest.sensor_time, s.lost, s.duplicates) == (1, 0, 100.0, 0, 0)


@pytest.mark.sockets
def test_malformed_datagrams_are_counted_and_logged(link, caplog):
    _tx, rx = link
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    good = encode_sample(sample("chest", 0))
    conflict = encode_sample(ImuSample(2, "chest", 1, 0.0, (1, 0, 0, 0)))  # chest again, with another id
    with caplog.at_level(logging.WARNING, logger="safecobot.interfaces.imu.receiver"):
        for data in (b"hello", good[:-1], b"SCIX" + good[4:], good, BAD["zero quaternion"][0], conflict):
            raw.sendto(data, ("127.0.0.1", rx.port))
        got = collect(rx, until=lambda r: r.datagrams == 6)
    raw.close()
    assert rx.malformed == 5 and rx.datagrams == 6 and [g.sample.name for g in got] == ["chest"]
    assert rx.stats("chest").sensor_id == 1
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert warnings and "malformed" in warnings[0].getMessage() and "bytes is shorter" in warnings[0].getMessage()


@pytest.mark.sockets
def test_staleness(link):
    tx, rx = link
    tx.send_sample("chest", (1, 0, 0, 0), 0.0)
    collect(rx, until=lambda r: r.stats("chest"))
    t0 = rx.stats("chest").receive_time
    assert rx.age("chest", now=t0 + 0.05) == pytest.approx(0.05)
    assert rx.age("forearm_left") == math.inf
    assert rx.stale(0.1, now=t0 + 0.05) == NAMES[1:]  # the four never heard from
    assert rx.stale(0.1, now=t0 + 0.5) == NAMES
    assert rx.fresh("chest", 0.1, now=t0 + 0.05).sequence == 0
    with pytest.raises(StaleSampleError, match=r"0\.5"):
        rx.fresh("chest", 0.1, now=t0 + 0.5)
    with pytest.raises(StaleSampleError, match="no sample"):
        rx.fresh("forearm_left", 10.0)
    assert rx.stale(10.0) == NAMES[1:] and rx.latest("forearm_left") is None and rx.stats("nope") is None


@pytest.mark.sockets
def test_wait_times_out_and_wakes(link):
    tx, rx = link
    t = time.monotonic()
    assert rx.wait(0.05) == [] and time.monotonic() - t >= 0.045
    threading.Timer(0.05, tx.send_sample, ("chest", (1, 0, 0, 0), 0.0)).start()
    t = time.monotonic()
    got = rx.wait(2.0)
    assert len(got) == 1 and time.monotonic() - t < 1.0


@pytest.mark.sockets
def test_background_thread(link):
    tx, rx = link
    rx.start()
    q = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
    for i in range(100):
        tx.send(NAMES, q, 0.01 * i)
    got = collect(rx, until=lambda r: all(s.received == 100 for s in r.all_stats().values()) and len(r.sensors) == 5)
    assert len(got) == 500 and all(s.lost == 0 for s in rx.all_stats().values())
    thread = rx._thread
    rx.close()
    assert not thread.is_alive() and rx.closed and rx.poll() == [] and rx.wait(0.01) == []
    rx.close()  # idempotent


@pytest.mark.sockets
def test_sender_errors(link, caplog):
    tx, rx = link
    with pytest.raises(ImuStreamError, match="sensor_ids"):
        tx.send_sample("left_foot", (1, 0, 0, 0), 0.0)
    with pytest.raises(ConfigurationError, match="sensor ids must be unique"):
        ImuSender("127.0.0.1", rx.port, sensor_ids={"a": 1, "b": 1})
    with pytest.raises(InputShapeError):
        tx.send(NAMES, np.ones((4, 4)) / 2, 0.0)
    with pytest.raises(ImuStreamError, match="norm"):  # a rejected call takes no sequence numbers
        tx.send(("chest", "forearm_left"), [(1, 0, 0, 0), (3, 0, 0, 0)], 0.0)
    assert tx.next_sequence("chest") == 0
    with pytest.raises(ConfigurationError, match=r"cannot resolve host 'no-such-host\.invalid'"):
        ImuSender("no-such-host.invalid", 9)
    with pytest.raises(ImuSendError, match="failed"):  # EMSGSIZE: not transient
        tx.transmit(bytes(70000))

    class Full:  # the OS's answer to a full buffer (the one thing loopback will not produce on demand)
        def sendto(self, *a):
            raise OSError(errno.ENOBUFS, "No buffer space available")

        def close(self):
            pass

    real, tx._sock = tx._sock, Full()
    with caplog.at_level(logging.WARNING, logger="safecobot.interfaces.imu.sender"):
        assert tx.send_sample("chest", (1, 0, 0, 0), 0.0) is False
        assert tx.send_sample("chest", (1, 0, 0, 0), 0.01) is False
    assert tx.send_errors == 2 and tx.next_sequence("chest") == 2  # lost like on the wire
    assert sum(r.levelno == logging.WARNING for r in caplog.records) == 1  # throttled
    tx._sock = real
    tx.close()
    with pytest.raises(ImuSendError, match="closed"):
        tx.send_sample("chest", (1, 0, 0, 0), 0.0)
    assert isinstance(ImuSendError("x"), OSError)


@pytest.mark.parametrize(
    "kwargs, what",
    [
        (dict(port=70000), r"UDP port must be an int in 0\.\.65535"),
        (dict(host=None), "host must be an address or host name"),
        (dict(sensor_ids={"chest": 1, "bad name!": 2}), "sensor name 'bad name!'"),
        (dict(sensor_ids=[("chest", 1)]), "sensor_ids must be a mapping"),
        (dict(first_sequence=-1), "first_sequence must be in"),
        (dict(frame=99), "unknown frame tag 99"),
        (dict(clock=0.0), "clock must be callable"),
    ],
)
def test_bad_sender_settings_are_configuration_errors(kwargs, what):
    args = dict(host="127.0.0.1", port=9) | kwargs
    with pytest.raises(ConfigurationError, match=what):
        ImuSender(**args)


def test_bad_receiver_settings_are_configuration_errors():
    with pytest.raises(ConfigurationError, match="max_pending must be an int >= 1"):
        ImuReceiver(max_pending=0)
    with pytest.raises(ConfigurationError, match=r"norm_tol must be a number in \[0, 1\)"):
        ImuReceiver(norm_tol=-0.1)
    with pytest.raises(ConfigurationError, match="window must be an int >= 1"):
        ImuReceiver(window=0)
    with pytest.raises(ConfigurationError, match="expected must be sensor names"):
        ImuReceiver(expected=(1, 2))
    with pytest.raises(ConfigurationError, match=r"UDP port must be an int in 0\.\.65535"):
        ImuReceiver(port=-1)


@pytest.mark.sockets
def test_receiver_port_0_binds_a_free_port_and_a_busy_port_is_refused():
    with ImuReceiver("127.0.0.1", 0) as rx:
        assert rx.port > 0 and rx.address == ("127.0.0.1", rx.port)
        with ImuSender("127.0.0.1", rx.port) as tx:
            assert tx.send_sample("chest", (1.0, 0.0, 0.0, 0.0), 0.0)
        assert [r.sample.name for r in rx.wait(2.0)] == ["chest"]  # it receives on the port it reports
        busy = rf"cannot listen on UDP 127\.0\.0\.1:{rx.port}: the port is in use"
        with pytest.raises(ConfigurationError, match=busy) as err:
            ImuReceiver("127.0.0.1", rx.port)
        assert err.value.__cause__.errno == errno.EADDRINUSE
    with pytest.raises(ConfigurationError, match="does not belong to this machine"):
        ImuReceiver("192.0.2.1", 0)  # TEST-NET-1: never a local address
