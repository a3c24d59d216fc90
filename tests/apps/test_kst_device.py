"""``safecobot serve kst``: the twin served as a KST server in its own process, driven by KstClient over
TCP; a server process stopped (SIGSTOP) in the middle of a motion is detected within the motion's bound."""

from __future__ import annotations

import os
import re
import signal
import threading
import time

import numpy as np
import pytest

from safecobot import robots
from safecobot.apps.kst_device import ROBOTS, make_twin, serve
from safecobot.apps.served_device import ServedDevice
from safecobot.errors import ConfigurationError, DeviceTimeoutError
from safecobot.interfaces.kst import KstClient
from safecobot.interfaces.kst.motion import plan_joint_ptp
from safecobot.interfaces.kst.motions import motion_margin

pytestmark = [pytest.mark.slow, pytest.mark.sockets]


def test_serve_kst_from_the_command_line():
    with ServedDevice("kst", "--duration", "60") as served:
        assert served.host == "127.0.0.1"
        with KstClient(*served.address, timeout=3.0, ack_delay=0.0) as c:
            np.testing.assert_allclose(c.getJointsPos(), robots.HOME, atol=1e-3)
            assert c.movePTPJointSpace(robots.HOME + 0.02, 1.0) is True
        assert served.stop() == 0, served.errors  # Ctrl-C: a clean stop with its summary
    assert "served 1 sessions" in served.output


def test_a_server_stopped_mid_motion_ends_the_wait_within_the_motions_bound():
    """SIGSTOP on ``serve kst`` 0.5 s into a blocking joint PTP of about 2 s: the client raises
    DeviceTimeoutError naming the motion once expected duration + margin + one request timeout have
    passed (about 4 s), not after motion_timeout (300 s)."""
    with ServedDevice("kst", "--duration", "300") as served:
        c = KstClient(*served.address, timeout=1.0, ack_delay=0.0)
        stop = threading.Timer(0.5, os.kill, (served.proc.pid, signal.SIGSTOP))
        try:
            q0 = c.joint_positions()
            target = q0 + np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            expected = plan_joint_ptp(c.model, q0, target, 0.2).duration
            bound = expected + motion_margin(expected) + c.timeout
            assert 1.0 < expected < 5.0 and c.motion_timeout == 300.0
            t0 = time.monotonic()
            stop.start()
            with pytest.raises(DeviceTimeoutError) as err:
                c.move_joints(target, 0.2)
            elapsed = time.monotonic() - t0
        finally:
            stop.cancel()
            os.kill(served.proc.pid, signal.SIGCONT)
        msg = str(err.value)
        assert msg.startswith("movePTPJointSpace to [0.4") and "did not answer getJointsPositions within 1 s" in msg
        m = re.search(r"\(expected ([\d.]+) s \+ margin ([\d.]+) s\)", msg)
        assert m and float(m.group(1)) == pytest.approx(expected, abs=0.01), msg
        assert expected + motion_margin(expected) <= elapsed <= bound + 1.5, (elapsed, bound)
        assert c.motion_pending
        c.disconnect()
        assert served.stop() == 0, served.errors


def test_serve_options_are_checked():
    assert sorted(ROBOTS) == ["iiwa14", "iiwa7"]
    with pytest.raises(ConfigurationError, match="--robot must be one of"):
        make_twin("iiwa99")
    with pytest.raises(ConfigurationError, match="--duration must be > 0 s"):
        serve(duration=0.0)
