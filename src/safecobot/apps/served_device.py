"""A simulated device server (``safecobot serve kst|tim ...``) run as its own process.

A real robot controller or laser scanner is another machine; benchmarks and tests that want the
same separation start the simulator as a child process on a free loopback port and read the
address from its banner (``... listening on HOST:PORT ...``, printed by
:func:`~safecobot.apps._serving.serve_until_stopped`). Both output pipes are drained on threads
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

#: The banner's address, as ``serve_until_stopped`` prints it.
LISTENING = re.compile(r"listening on ([\d.]+):(\d+)")


class ServedDevice:
    """``safecobot serve KIND --port 0 ARGS...`` in a child process; a context manager.

    Parameters
    ----------
    kind : str
        ``"kst"`` (the simulated Sunrise controller) or ``"tim"`` (the simulated TiM scanner).
    *args : str
        More command-line options for ``safecobot serve KIND`` (e.g. ``"--duration", "60"``).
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
        if kind not in ("kst", "tim"):
            raise ConfigurationError(f"kind must be 'kst' or 'tim', got {kind!r}")
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "safecobot.apps.cli", "serve", kind, "--port", "0", *map(str, args)],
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
            match = next((m for m in map(LISTENING.search, list(self._out)) if m), None)
            if match is None and (self.proc.poll() is not None or time.monotonic() > end):
                self.kill()
                raise DeviceTimeoutError(
                    f"'safecobot serve {kind}' did not start within {start_timeout} s "
                    f"(exit code {self.proc.returncode}); output {self.output!r}, "
                    f"errors {self.errors!r}"
                )
            time.sleep(0.02)
        self.host, self.port = match.group(1), int(match.group(2))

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
