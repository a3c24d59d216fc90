"""``safecobot bench kst``: its cases stream through the real client and server, and its section renders."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.apps.bench import SUITES
from safecobot.apps.bench import kst as bench
from safecobot.apps.kst_device import make_twin
from safecobot.interfaces.kst import KstServer


@pytest.mark.sockets
def test_registered_and_a_chunk_measures_round_trips():
    assert SUITES["kst"] == "safecobot.apps.bench.kst"
    with KstServer(make_twin(), port=0) as server:
        host, port = server.address
        rtt, wall, lost = bench._chunk(host, port, 50, 10, servo=True)
        assert rtt.shape == (50,) and lost == 0 and np.all(rtt > 0) and wall > 0.04  # paced at 1 kHz
        rtt, _, _ = bench._chunk(host, port, 20, 5, servo=True, feedback="pair")
        assert np.median(rtt) < 0.02  # TCP_NODELAY on: no Nagle / delayed-ACK stall
        rtt, _, _ = bench._chunk(host, port, 20, 5, servo=False)
        assert rtt.shape == (20,)


def test_markdown_section():
    res = {
        "command": "safecobot bench kst --quick",
        "machine": "test box",
        "load_average": [0.5, 0.6],
        "cases": [{"case": "x", "n": 10, "p50_s": 3e-4, "p99_s": 9e-4, "max_s": 2e-3, "rate_hz": 1000.0, "lost": 0}],
    }
    body = bench.markdown_body(res)
    assert "`safecobot bench kst --quick`" in body and "| x | 10 | 300 µs | 900 µs | 2.00 ms | 1000 Hz | 0 |" in body
