"""``safecobot serve tim``: the twin cell served as a TiM5xx, read back with TimClient over TCP."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from safecobot.apps.served_device import ServedDevice
from safecobot.errors import ConfigurationError
from safecobot.interfaces.sick import Dialect, TimClient


@pytest.fixture
def served():
    with ServedDevice("tim", "--seed", "3", "--duration", "60") as device:
        yield device


@pytest.mark.slow
@pytest.mark.sockets
def test_serve_tim_streams_the_coworkers_legs_and_stops_on_ctrl_c(served):
    with TimClient(*served.address, dialect=Dialect.COLA_B, timeout=2.0) as tim:
        info = tim.device_info()
        tim.start_stream()
        scans = list(tim.scans(count=12, timeout=2.0))
        tim.stop_stream()
    assert info.device_type == "TiM561" and info.device_state == 1
    assert all(s.n_beams == 811 and s.frequency_hz == 15.0 for s in scans)
    assert np.all(np.diff([s.scan_counter for s in scans]) == 1)
    echoes = [s.ranges_m[s.valid] for s in scans]
    assert all(3 <= e.size < 811 for e in echoes)  # the legs, nothing else in range (blind: the robot)
    assert all(((e > 0.05) & (e < 8.0)).all() for e in echoes)
    first, last = scans[0], scans[-1]  # 11/15 s of walking at 1 m/s moves the legs
    moved = np.abs(np.where(first.valid, first.ranges_m, 0) - np.where(last.valid, last.ranges_m, 0))
    assert moved.max() > 0.2 and not np.array_equal(first.valid, last.valid)
    dt = np.diff([s.time_since_startup_us for s in scans]) * 1e-6
    assert np.allclose(dt, 1 / 15, atol=0.03)  # paced in real time by the device clock
    assert served.stop() == 0, served.errors  # Ctrl-C
    assert "stopping (Ctrl-C)" in served.output and "served" in served.output
    assert f"listening on {served.host}:{served.port} " in served.output  # --port 0: the bound port is printed


def test_serve_refuses_bad_options_before_building_anything():
    from safecobot.apps.tim_device import serve

    with pytest.raises(ConfigurationError, match="--beams must be 811"):
        serve(beams=100)
    with pytest.raises(ConfigurationError, match="--duration must be > 0"):
        serve(duration=-1.0)


@pytest.mark.slow
@pytest.mark.sockets
def test_serve_refuses_a_busy_port():
    from safecobot.apps.tim_device import serve

    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen(1)
    try:
        port = busy.getsockname()[1]
        with pytest.raises(ConfigurationError, match=rf"cannot listen on TCP 127\.0\.0\.1:{port}: the port is in use"):
            serve(port=port, duration=1.0)
    finally:
        busy.close()
