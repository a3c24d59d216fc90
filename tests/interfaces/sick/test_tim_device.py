"""``safecobot serve tim``: the twin cell served as a TiM5xx, read back with TimClient over TCP."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from safecobot.interfaces.sick import Dialect, TimClient


def _wait_for_line(proc: subprocess.Popen, pattern: str, timeout: float) -> re.Match:
    """Read the child's stdout until ``pattern`` matches (on a thread: readline has no timeout)."""
    found: list = []
    lines: list[str] = []

    def reader():
        for line in proc.stdout:
            lines.append(line)
            m = re.search(pattern, line)
            if m:
                found.append(m)
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(timeout)
    if not found:
        proc.kill()
        raise AssertionError(f"no line matching {pattern!r} within {timeout} s; got {lines!r}, "
                             f"stderr {proc.stderr.read() if proc.poll() is not None else ''!r}")
    return found[0]


@pytest.fixture
def served():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "safecobot.apps.cli", "serve", "tim", "--port", "0",
                             "--seed", "3", "--duration", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        m = _wait_for_line(proc, r"listening on ([\d.]+):(\d+)", timeout=120)
        yield proc, m.group(1), int(m.group(2))
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)


def test_serve_tim_streams_the_coworkers_legs_and_stops_on_ctrl_c(served):
    proc, host, port = served
    with TimClient(host, port, dialect=Dialect.COLA_B, timeout=2.0) as tim:
        info = tim.device_info()
        tim.start_stream()
        scans = list(tim.scans(count=12, timeout=2.0))
        tim.stop_stream()
    assert info.device_type == "TiM561" and info.device_state == 1
    assert all(s.n_beams == 811 and s.frequency_hz == 15.0 for s in scans)
    assert np.all(np.diff([s.scan_counter for s in scans]) == 1)
    echoes = [s.ranges_m[s.valid] for s in scans]
    assert all(3 <= e.size < 811 for e in echoes)             # the legs, nothing else in range (blind: the robot)
    assert all(((e > 0.05) & (e < 8.0)).all() for e in echoes)
    first, last = scans[0], scans[-1]                          # 11/15 s of walking at 1 m/s moves the legs
    moved = np.abs(np.where(first.valid, first.ranges_m, 0) - np.where(last.valid, last.ranges_m, 0))
    assert moved.max() > 0.2 and not np.array_equal(first.valid, last.valid)
    dt = np.diff([s.time_since_startup_us for s in scans]) * 1e-6
    assert np.allclose(dt, 1 / 15, atol=0.03)                 # paced in real time by the device clock
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "stopping (Ctrl-C)" in out and "served" in out


def test_serve_refuses_bad_options_before_building_anything():
    from safecobot.apps.tim_device import serve
    from safecobot.errors import ModelError

    with pytest.raises(ModelError, match="--beams must be 811"):
        serve(beams=100)
    with pytest.raises(ModelError, match="--duration must be > 0"):
        serve(duration=-1.0)
