"""Helpers of the TiM5xx tests: a synthetic scan source and raw-socket readers."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np

from safecobot.interfaces.sick import SourceScan
from safecobot.interfaces.sick.framing import Frame, FrameSplitter
from safecobot.interfaces.sick.sopas import parse_message

#: Scan rate of the test servers [Hz]: fast, so streaming tests take a fraction of a second.
FAST_RATE = 100.0


class MovingObject:
    """A synthetic scan source: a wall at 4 m and a 'leg' at 1.5 m whose beams move by one per scan.

    Thread-safe (called from the server's measurement thread, inspected from the test)."""

    def __init__(self, n_beams: int = 811, rssi: bool = False) -> None:
        self.n = n_beams
        self.rssi = rssi
        self.calls = 0
        self.fail = False
        self._lock = threading.Lock()

    def __call__(self) -> SourceScan:
        with self._lock:
            if self.fail:
                raise RuntimeError("simulated sensor fault")
            self.calls += 1
            k = self.calls
        r = np.full(self.n, 4.0)
        r[:10] = 0.0  # no echo at the left edge
        c = (100 + k) % (self.n - 20) + 10
        r[c : c + 5] = 1.5  # the moving object
        rssi = np.where(r > 0, 50 + (np.arange(self.n) % 200), 0) if self.rssi else None
        return SourceScan(r, rssi, k)


def raw_connect(server, timeout: float = 2.0) -> socket.socket:
    s = socket.create_connection(server.address, timeout=timeout)
    s.settimeout(timeout)
    return s


class RawReader:
    """Reads whole frames (and their SOPAS messages) from a raw socket."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.splitter = FrameSplitter()
        self.frames: list = []

    def frame(self, timeout: float = 2.0) -> Frame:
        deadline = time.monotonic() + timeout
        while not self.frames:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no frame")
            self.sock.settimeout(left)
            data = self.sock.recv(65536)
            if not data:
                raise ConnectionError("closed")
            self.frames += [f for f in self.splitter.feed(data) if isinstance(f, Frame)]
        return self.frames.pop(0)

    def reply(self, timeout: float = 2.0, skip_scans: bool = True):
        """The next frame that is not a streamed scan, as (frame, message)."""
        while True:
            f = self.frame(timeout)
            m = parse_message(f)
            if not (skip_scans and m.kind == "sSN"):
                return f, m
