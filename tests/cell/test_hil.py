"""Hardware in the loop over real loopback sockets, every part its own process: ``safecobot serve cell``
(the twin's robot, scanner and IMUs over KST, CoLa and UDP) and ``safecobot run SCENARIO --robot
kst://... --scanner tim://... --imus udp://...`` (the runtime on real-device drivers).

The served world's ground truth (its metrics.json) is the oracle: the runtime never sees it.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from hil_helpers import TcpRelay, free_udp_port, start_runtime

from safecobot.apps._serving import WORLD_STARTED
from safecobot.apps.served_device import ServedDevice
from safecobot.cell.record import CONTROLLING, HELD_STALE_SOURCE
from waiting import settle

pytestmark = [pytest.mark.sockets, pytest.mark.slow]

RUNTIME_TIMEOUT = 120.0  # s: a bound that turns a hang into a failure, not a timing requirement


def serve(tmp_path, scenario: str = "assembly"):
    imu_port = free_udp_port()
    served = ServedDevice(
        "cell", scenario, "--imu-to", f"127.0.0.1:{imu_port}", "--out", str(tmp_path / "truth"), "--duration", "300"
    )
    return served, imu_port


def finish(runtime, timeout: float = RUNTIME_TIMEOUT) -> tuple[int, str, str]:
    try:
        out, err = runtime.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        runtime.kill()
        out, err = runtime.communicate()
        raise AssertionError(f"the runtime did not end within {timeout} s; stderr: {err[-3000:]}") from None
    return runtime.returncode, out, err


def test_the_runtime_completes_the_task_with_no_contact_in_the_ground_truth(tmp_path):
    served, imu_port = serve(tmp_path)
    try:
        runtime = start_runtime(
            "assembly", served.addresses["kst"], served.addresses["tim"], imu_port, tmp_path / "run"
        )
        code, _, err = finish(runtime)
    finally:
        served.stop(signal.SIGINT)
    assert code == 0, err[-3000:]
    run = json.loads((tmp_path / "run" / "metrics.json").read_text())
    truth = json.loads((tmp_path / "truth" / "metrics.json").read_text())
    assert run["task_completed"] is True
    assert truth["started"] and truth["kst_sessions"] == 1
    assert truth["contact"] is False and truth["contact_while_moving"] is False and truth["min_true_distance_m"] > 0.0
    for key in ("cycle_period_ms_p50", "cycle_period_ms_p99", "deadline_miss_fraction"):
        assert np.isfinite(run[key])
    assert run["scan_latency_ms_p50"] < 100.0 and run["imu_latency_ms_p50"] < 50.0


def test_an_interrupted_scanner_stream_stands_the_robot_still_and_it_resumes(tmp_path):
    served, imu_port = serve(tmp_path)
    relay = TcpRelay(served.addresses["tim"])
    try:
        runtime = start_runtime(
            "assembly", served.addresses["kst"], relay.address, imu_port, tmp_path / "run", "--duration", "8"
        )
        settle(lambda: served.output, lambda text: WORLD_STARTED in text, timeout=90)
        time.sleep(3.0)  # past the calibration, the robot on its way
        relay.pause()  # the scanner's link goes down for 1.5 s
        time.sleep(1.5)
        relay.resume()
        code, _, err = finish(runtime)
    finally:
        relay.close()
        served.stop(signal.SIGINT)
    assert code == 0, err[-3000:]
    run = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert run["stale_sensor_events"] >= 1 and run["cycles_held_for_stale_sensor"] > 0
    assert "laser scanner stale" in err and "fresh again: the robot resumes" in err
    mode = np.load(tmp_path / "run" / "cycles.npz")["mode"]
    held = np.flatnonzero(mode == HELD_STALE_SOURCE)
    assert held.size and (mode[held[-1] :] == CONTROLLING).any()  # it moved again after the outage
    qd = np.load(tmp_path / "run" / "cycles.npz")["qd_cmd"]
    assert np.all(qd[held] == 0.0)  # standing still while stale
    truth = json.loads((tmp_path / "truth" / "metrics.json").read_text())
    assert truth["contact"] is False


def test_a_killed_kst_server_stops_the_runtime_with_a_typed_error(tmp_path):
    served, imu_port = serve(tmp_path)
    try:
        runtime = start_runtime(
            "assembly", served.addresses["kst"], served.addresses["tim"], imu_port, tmp_path / "run", "--duration", "30"
        )
        settle(lambda: served.output, lambda text: WORLD_STARTED in text, timeout=90)
        time.sleep(2.0)
        served.proc.kill()  # the robot controller dies: no reply, the connection reset
        t = time.monotonic()
        code, _, err = finish(runtime, timeout=30.0)
        ended = time.monotonic() - t
    finally:
        served.kill()
    assert code == 2, err[-3000:]
    last = err.strip().splitlines()[-1]
    assert last.startswith("safecobot run: ") and "KST server" in last, last
    assert "Traceback" not in err
    assert ended < 15.0  # nothing hangs
