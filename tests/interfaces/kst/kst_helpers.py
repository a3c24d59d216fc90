"""Helpers of the KST tests: the twin, a raw line reader, and an iiwaPy3-style socket."""

from __future__ import annotations

import socket
import time

import numpy as np

from safecobot import robots
from safecobot.sim import TwinRobot
from waiting import settle  # re-exported for the KST tests


def make_twin(q0=None, hooks=()) -> TwinRobot:
    q0 = robots.HOME if q0 is None else q0
    twin = TwinRobot(robots.iiwa14(), q0=q0, hooks=tuple(hooks))
    twin.command_joint_positions(q0)
    return twin


class Raw:
    """A raw client socket with a line reader (what MATLAB's fgets does), for byte-level tests."""

    def __init__(self, address, timeout: float = 2.0) -> None:
        self.sock = socket.create_connection(address, timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.buf = b""

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def line(self, timeout: float = 2.0) -> str:
        end = time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no line within {timeout} s (have {self.buf!r})")
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            if not data:
                raise ConnectionError(f"closed by the server (have {self.buf!r})")
            self.buf += data
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode()

    def ask(self, data: bytes, timeout: float = 2.0) -> str:
        self.send(data)
        return self.line(timeout)

    def silent(self, wait: float = 0.15) -> bool:
        """True if nothing arrives within ``wait`` seconds."""
        if self.buf:
            return False
        self.sock.settimeout(wait)
        try:
            data = self.sock.recv(65536)
        except TimeoutError:
            return True
        self.buf += data
        return not data

    def close(self) -> None:
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class IiwaPy3Socket:
    """The original iiwaPy3 ``mySock`` wire behaviour, restated from the spec (§4.1): ``send`` (not
    sendall) of the text, one ``recv(1024)`` per reply, no timeout on the socket (the test passes one
    so that a hang fails instead of blocking forever), Senders messages with a double line end."""

    def __init__(self, address, hang_timeout: float = 5.0) -> None:
        self.sock = socket.create_connection(address)
        self.sock.settimeout(hang_timeout)  # iiwaPy3 has none: a hang would block forever

    def send(self, text: str) -> None:
        self.sock.send(text.encode())

    def receive(self) -> str:
        return self.sock.recv(1024).decode("utf-8")

    # the iiwaPy3 helpers as they go on the wire (spec §4.1, §4.2)
    def ptp_send(self, cmd: str) -> str:
        self.send(cmd + "\n")
        msg = self.receive()
        time.sleep(0.05)
        return msg

    def senders_send(self, data: str) -> str:
        self.send(data + "\n")  # data already ends in \n: the double line end
        return self.receive()

    def getters_send(self, cmd: str, size: int) -> list[float]:
        self.send(cmd + "\n")
        msg = self.receive()
        out = []
        for tok in msg.split("_")[:size]:
            try:
                out.append(float(tok))
            except ValueError:
                pass
        return out

    def real_time_send(self, cmd: str) -> str:
        self.send(cmd + "\n")
        msg = self.receive()
        time.sleep(0.3)
        return msg

    def close(self) -> None:
        self.send("end\n")
        time.sleep(0.2)
        self.sock.close()


def iiwapy3_joints(q) -> str:
    """iiwaPy3's joint formatting: ``str(math.ceil(v * 10000) / 10000)`` (spec §1.4)."""
    import math

    return "_".join(str(math.ceil(v * 10000) / 10000) for v in np.asarray(q, dtype=float)) + "_"


def executed_velocity(controller, duration: float = 0.1, timeout: float = 30.0) -> np.ndarray:
    """Joint velocities (7,) [rad/s] that the server's controller executed over ``duration`` s of its own
    (simulated) time, from two of its snapshots: independent of how fast wall-clock time passes."""
    a = controller.snapshot()
    b = settle(controller.snapshot, lambda s: s.time - a.time >= duration, timeout)
    return (b.q - a.q) / (b.time - a.time)
