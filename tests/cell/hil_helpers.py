"""Helpers of the hardware-in-the-loop tests: a TCP relay that can interrupt a stream, a free UDP port,
and the runtime (``safecobot run``) as a child process."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import threading
from pathlib import Path


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class TcpRelay:
    """Forwards every connection to ``target`` (host, port) through a loopback port of its own.

    ``pause()`` stops forwarding what the target sends (the bytes wait in the relay, as in a
    switch whose link went down and came back) until ``resume()``; connections the client opens
    meanwhile are accepted and held too. It is a piece of network, not a device.
    """

    def __init__(self, target: tuple[str, int]) -> None:
        self.target = target
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.address = self.listener.getsockname()[:2]
        self._flowing = threading.Event()
        self._flowing.set()
        self._stop = threading.Event()
        self._socks: list[socket.socket] = []
        self.connections = 0
        threading.Thread(target=self._accept, daemon=True).start()

    def pause(self) -> None:
        self._flowing.clear()

    def resume(self) -> None:
        self._flowing.set()

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                client, _ = self.listener.accept()
            except OSError:
                return
            try:
                server = socket.create_connection(self.target, timeout=5.0)
            except OSError:
                client.close()
                continue
            server.settimeout(None)
            self.connections += 1
            self._socks += [client, server]
            threading.Thread(target=self._pipe, args=(client, server, False), daemon=True).start()
            threading.Thread(target=self._pipe, args=(server, client, True), daemon=True).start()

    def _pipe(self, src: socket.socket, dst: socket.socket, gated: bool) -> None:
        try:
            while not self._stop.is_set():
                data = src.recv(65536)
                if not data:
                    break
                if gated:
                    while not self._flowing.wait(0.05):
                        if self._stop.is_set():
                            return
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                with contextlib.suppress(OSError):
                    s.shutdown(socket.SHUT_RDWR)

    def close(self) -> None:
        self._stop.set()
        self._flowing.set()
        for s in (self.listener, *self._socks):
            with contextlib.suppress(OSError):
                s.close()


def start_runtime(scenario: str, kst, tim, imu_port: int, out: Path, *extra: str) -> subprocess.Popen:
    """``safecobot run SCENARIO --robot kst://... --scanner tim://... --imus udp://...`` as a child."""
    cmd = [
        sys.executable,
        "-m",
        "safecobot.apps.cli",
        "run",
        scenario,
        "--robot",
        f"kst://{kst[0]}:{kst[1]}",
        "--scanner",
        f"tim://{tim[0]}:{tim[1]}",
        "--imus",
        f"udp://127.0.0.1:{imu_port}",
        "--out",
        str(out),
        *extra,
    ]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
