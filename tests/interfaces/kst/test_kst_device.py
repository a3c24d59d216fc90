"""``safecobot serve kst``: the twin served as a KST server, driven by KstClient over TCP."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading

import numpy as np

from safecobot import robots
from safecobot.interfaces.kst import KstClient


def test_serve_kst_from_the_command_line():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "safecobot.apps.cli", "serve", "kst", "--port", "0",
                             "--duration", "60"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    found: list = []

    def reader():
        for line in proc.stdout:
            m = re.search(r"listening on ([\d.]+):(\d+)", line)
            if m:
                found.append(m)
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(120)
    try:
        assert found, proc.stderr.read() if proc.poll() is not None else "no listening line"
        host, port = found[0].group(1), int(found[0].group(2))
        assert host == "127.0.0.1"
        with KstClient(host, port, timeout=3.0, ack_delay=0.0) as c:
            np.testing.assert_allclose(c.getJointsPos(), robots.HOME, atol=1e-3)
            assert c.movePTPJointSpace(robots.HOME + 0.02, 1.0) is True
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
    assert "served 1 sessions" in out
