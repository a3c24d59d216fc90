"""A simulated device server (``safecobot serve kst|tim|cell ...``) run as its own process.

A real robot controller or laser scanner is another machine; benchmarks and tests that want the
same separation start the simulator as a child process on a free loopback port and read the
address from its banner (``... listening on HOST:PORT ...``, printed by
:func:`~safecobot.apps._serving.serve_until_stopped`; ``serve cell`` prints the KST server's and
the TiM's, then a ready line, and :attr:`ServedDevice.addresses` holds both). Both output pipes are drained on threads
for the child's whole life, so a chatty server never blocks on a full pipe and everything it
printed is there to inspect after it stops.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

from ..errors import ConfigurationError, DeviceTimeoutError
from ._serving import CELL_READY

#: The banner's address, as ``serve_until_stopped`` prints it.
LISTENING = re.compile(r"listening on ([\d.]+):(\d+)")
#: Which server a banner names: ``KST server simulator listening on ...``, ``TiM5xx simulator ...``.
SERVERS = {
    "kst": re.compile(r"KST server simulator listening on ([\d.]+):(\d+)"),
    "tim": re.compile(r"TiM5xx simulator listening on ([\d.]+):(\d+)"),
}
#: The ports ``serve KIND`` is given (0: any free one).
PORT_OPTIONS = {"kst": ("--port",), "tim": ("--port",), "cell": ("--kst-port", "--tim-port")}


class ServedDevice:
    """``safecobot serve KIND --port 0 ARGS...`` in a child process; a context manager.

    Parameters
    ----------
    kind : str
        ``"kst"`` (the simulated Sunrise controller), ``"tim"`` (the simulated TiM scanner) or
        ``"cell"`` (a scenario's whole twin cell: both, and the IMU stream).
    *args : str
        More command-line options for ``safecobot serve KIND`` (e.g. ``"--duration", "60"``; for a
        cell the scenario and ``"--imu-to", "127.0.0.1:PORT"``).
    start_timeout : float
        How long to wait for the banner [s] (the first start compiles Numba kernels).

    Raises
    ------
    ConfigurationError
        An unknown ``kind``.
    DeviceTimeoutError
        The child printed no banner within ``start_timeout``, or exited first (its output is in the
        message); the child is killed.
    """

    def __init__(self, kind: str, *args: str, start_timeout: float = 120.0) -> None:
        if kind not in PORT_OPTIONS:
            raise ConfigurationError(f"kind must be 'kst', 'tim' or 'cell', got {kind!r}")
        self.kind = kind
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        ports = [x for option in PORT_OPTIONS[kind] for x in (option, "0")]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "safecobot.apps.cli", "serve", kind, *ports, *map(str, args)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        self._out: list[str] = []
        self._err: list[str] = []
        self._readers = [
            threading.Thread(target=self._drain, args=(self.proc.stdout, self._out), daemon=True),
            threading.Thread(target=self._drain, args=(self.proc.stderr, self._err), daemon=True),
        ]
        for t in self._readers:
            t.start()
        end = time.monotonic() + start_timeout
        match = None
        while match is None:
            lines = list(self._out)
            ready = kind != "cell" or any(CELL_READY in line for line in lines)
            match = next((m for m in map(LISTENING.search, lines) if m), None) if ready else None
            if match is None and (self.proc.poll() is not None or time.monotonic() > end):
                self.kill()
                raise DeviceTimeoutError(
                    f"'safecobot serve {kind}' did not start within {start_timeout} s "
                    f"(exit code {self.proc.returncode}); output {self.output!r}, "
                    f"errors {self.errors!r}"
                )
            time.sleep(0.02)
        self.host, self.port = match.group(1), int(match.group(2))
        #: Every server's address by name (``"kst"``, ``"tim"``) from the banners.
        self.addresses: dict[str, tuple[str, int]] = {}
        for line in lines:
            for name, pattern in SERVERS.items():
                m = pattern.search(line)
                if m:
                    self.addresses[name] = (m.group(1), int(m.group(2)))

    @staticmethod
    def _drain(pipe, lines: list[str]) -> None:
        for line in pipe:
            lines.append(line)

    @property
    def address(self) -> tuple[str, int]:
        return self.host, self.port

    @property
    def output(self) -> str:
        """Everything the child printed on stdout so far."""
        return "".join(self._out)

    @property
    def errors(self) -> str:
        """Everything the child printed on stderr so far (its log)."""
        return "".join(self._err)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
        """Send ``sig`` (Ctrl-C by default: the server stops cleanly and prints its summary), wait
        at most ``timeout`` [s] (then kill it) and return its exit code; idempotent."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill()
        for t in self._readers:  # the pipes close with the child: all its output is in
            t.join(5.0)
        return self.proc.returncode

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()

    def __enter__(self) -> ServedDevice:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


__all__ = ["ServedDevice", "LISTENING"]
