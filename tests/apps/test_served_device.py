"""ServedDevice: ``safecobot serve ...`` as a child process, its address read from the banner."""

from __future__ import annotations

import signal
import socket

import pytest

from safecobot.apps.served_device import LISTENING, ServedDevice
from safecobot.errors import ConfigurationError, DeviceTimeoutError

pytestmark = pytest.mark.sockets  # child processes serving on loopback ports


def test_banner_pattern():
    m = LISTENING.search("KST server simulator listening on 127.0.0.1:40123 (iiwa14, flange none, 1 kHz twin)")
    assert m and m.group(1) == "127.0.0.1" and m.group(2) == "40123"


def test_unknown_kind_is_refused_before_starting_anything():
    with pytest.raises(ConfigurationError, match="kind must be 'kst', 'tim' or 'cell'"):
        ServedDevice("ur5")


def test_a_child_that_exits_is_a_clear_error_with_its_output():
    with pytest.raises(DeviceTimeoutError, match=r"did not start.*exit code 2.*--robot must be one of"):
        ServedDevice("kst", "--robot", "iiwa99")


def test_serves_on_a_free_loopback_port_and_stops_idempotently():
    served = ServedDevice("kst", "--duration", "60")
    try:
        assert served.host == "127.0.0.1" and served.port > 0
        with socket.create_connection(served.address, timeout=10):  # something listens there
            pass
    finally:
        code = served.stop(signal.SIGINT)
    assert code == 0 and served.stop() == 0
    assert "listening on 127.0.0.1:" in served.output and "served 1 sessions" in served.output
