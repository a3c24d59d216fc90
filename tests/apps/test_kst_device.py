"""``safecobot serve kst``: the twin served as a KST server, driven by KstClient over TCP."""

from __future__ import annotations

import numpy as np

from safecobot import robots
from safecobot.apps.served_device import ServedDevice
from safecobot.interfaces.kst import KstClient


def test_serve_kst_from_the_command_line():
    with ServedDevice("kst", "--duration", "60") as served:
        assert served.host == "127.0.0.1"
        with KstClient(*served.address, timeout=3.0, ack_delay=0.0) as c:
            np.testing.assert_allclose(c.getJointsPos(), robots.HOME, atol=1e-3)
            assert c.movePTPJointSpace(robots.HOME + 0.02, 1.0) is True
        assert served.stop() == 0, served.errors  # Ctrl-C: a clean stop with its summary
    assert "served 1 sessions" in served.output
