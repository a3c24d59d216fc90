"""Run a simulated device server from the command line: banner, wait for Ctrl-C or a duration, stop."""

from __future__ import annotations

import time

from rich.console import Console


def serve_until_stopped(server, banner: str, duration: float | None, console: Console) -> None:
    """Start ``server``, print ``banner`` with its address, run until ``duration`` [s] or Ctrl-C, stop it."""
    server.start()
    h, p = server.address
    console.print(banner.format(host=h, port=p), highlight=False, soft_wrap=True)
    console.file.flush()  # whoever waits for this line (a test, a script) reads a pipe
    t0 = time.monotonic()
    try:
        while server.running and (duration is None or time.monotonic() - t0 < duration):
            time.sleep(0.1)
    except KeyboardInterrupt:
        console.print("stopping (Ctrl-C)")
    finally:
        server.stop()
