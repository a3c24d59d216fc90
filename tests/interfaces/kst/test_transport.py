"""KstClient's request/reply stream: connection lifecycle, typed connect errors, timeouts and resynchronisation,
a server that closes, nak replies."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from kst_helpers import settle

from safecobot import robots
from safecobot.errors import (
    ConnectionClosedError,
    DeviceConnectionError,
    DeviceTimeoutError,
    KstNakError,
    KstReplyError,
    KstStateError,
)
from safecobot.interfaces.kst import KstClient

pytestmark = pytest.mark.sockets

Q = robots.HOME


def test_networking(client, server):
    assert 0 < client.ping() < np.inf  # answered (a late reply raises DeviceTimeoutError)
    delays = client.net_updateDelay(20)
    assert delays.shape == (20,) and np.all(delays > 0)
    client.net_turnOffServer()
    assert not client.connected
    settle(lambda: server.connected, lambda connected: not connected)  # it serves one client at a time
    client.net_establishConnection()
    np.testing.assert_allclose(client.getJointsPos(), Q, atol=1e-3)
    client.disconnect()  # leave without end: the server waits for the next client
    settle(lambda: server.connected, lambda connected: not connected)
    with KstClient(*server.address, model=client.model, ack_delay=0.0) as c2:
        assert c2.getJointsPos().shape == (7,)
    assert server.sessions == 3


def test_connect_errors_are_typed():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(DeviceConnectionError, match=f"cannot connect to the KST server at 127.0.0.1:{port}") as err:
        KstClient("127.0.0.1", port, timeout=0.5)  # nothing listens: refused
    assert not isinstance(err.value, ConnectionClosedError)  # no connection was ever open
    c = KstClient("127.0.0.1", port, connect=False)
    with pytest.raises(ConnectionClosedError, match="not connected"):
        c.joint_positions()


class _SlowPeer:
    """A peer that answers every line with a joint vector of its count; the first answer waits until the
    test sets ``release`` (a laggy controller whose reply comes only after the client gave up: no race)."""

    def __init__(self) -> None:
        self.release = threading.Event()
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.address = self.listener.getsockname()
        self.count = 0
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        conn, _ = self.listener.accept()
        buf = b""
        while True:
            try:
                data = conn.recv(4096)
            except OSError:
                return
            if not data:
                return
            buf += data
            while b"\n" in buf:
                _, buf = buf.split(b"\n", 1)
                self.count += 1
                if self.count == 1:
                    self.release.wait(30.0)
                try:
                    conn.sendall(("_".join(f"{self.count}.0" for _ in range(7)) + "_\n").encode())
                except OSError:
                    return


def test_timeout_raises_a_typed_error_then_the_next_request_resynchronises():
    peer = _SlowPeer()
    c = KstClient(*peer.address, timeout=0.1, ack_delay=0.0)
    with pytest.raises(DeviceTimeoutError):
        c.getJointsPos()  # reply 1 is held back
    peer.release.set()  # now it comes, late
    c.timeout = 1.0
    q = c.getJointsPos()  # drains reply 1, probes (reply 2), then asks (reply 3)
    assert c.resyncs == 1
    assert q[0] == 3.0
    c.disconnect()


def test_server_that_closes_raises_connection_closed(server, twin):
    c = KstClient(*server.address, model=twin.model, ack_delay=0.0)
    server.stop()
    with pytest.raises((ConnectionClosedError, DeviceTimeoutError)):
        c.getJointsPos()
    c.disconnect()
    with pytest.raises(ConnectionClosedError):
        c.getJointsPos()


def test_nak_raises_a_typed_error(client):
    with pytest.raises(KstNakError):
        client._values(b"hello\n", 7, "hello")
    assert client.getJointsPos().shape == (7,)


class _ChunkPeer:
    """A peer that answers the k-th request line with ``replies[k]``: a list of byte chunks sent one
    ``sendall`` each, 20 ms apart (one reply in several ``recv``, or several replies in one)."""

    def __init__(self, replies: list[list[bytes]]) -> None:
        self.replies = list(replies)
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.address = self.listener.getsockname()
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        conn, _ = self.listener.accept()
        buf = b""
        while self.replies:
            data = conn.recv(4096)
            if not data:
                return
            buf += data
            while b"\n" in buf and self.replies:
                _, buf = buf.split(b"\n", 1)
                for chunk in self.replies.pop(0):
                    conn.sendall(chunk)
                    time.sleep(0.02)
        conn.recv(4096)  # until the client leaves


def test_replies_split_across_reads_or_coalesced_are_framed():
    joints = b"0.1_0.2_0.3_0.4_0.5_0.6_0.7_\n"
    peer = _ChunkPeer(
        [
            [joints[:5], joints[5:17], joints[17:]],  # one reply in three reads
            [joints + b"1\n\n"],  # two replies in one read (a joint vector, then a pin's 1 and empty line)
            [],  # answered by the previous read already
            [b"hello_\n"],  # not a joint vector
        ]
    )
    with KstClient(*peer.address, timeout=1.0, ack_delay=0.0) as c:
        np.testing.assert_array_equal(c.joint_positions(), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
        np.testing.assert_array_equal(c.joint_positions(), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
        assert c.input_pin(3) is True  # the empty line after it carried nothing
        with pytest.raises(KstReplyError):
            c.joint_positions()
        assert c.timeouts == 0 and c.requests == 4


def test_main_thread_requests_are_refused_in_a_servo_mode(client):
    client.start_joint_servo()
    for request in (client.tcp_pose, client.tcp_force, lambda: client.set_tool(np.eye(4))):
        with pytest.raises(KstStateError, match="only after servo_joints stops"):
            request()
    client.stop_servo()
    assert client.tcp_pose().shape == (4, 4)
