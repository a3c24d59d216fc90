"""What every server of the command line does alike: refuse a port in use, run until stopped.

``safecobot serve tim|kst`` and ``safecobot view`` all refuse a port that is in use (one line, exit
code 2) instead of moving to another one, and take ``--port 0`` for any free port, whose number they
print.
"""

from __future__ import annotations

import socket
import time
from typing import TYPE_CHECKING

from ..errors import ConfigurationError

if TYPE_CHECKING:
    from rich.console import Console


def check_port_free(host: str, port: int) -> None:
    """Raise ConfigurationError if nothing can listen on ``host:port`` now (port 0 is always free).

    Binds a throwaway socket the way the servers do (``SO_REUSEADDR``, so a port whose last
    connection is still in TIME_WAIT counts as free, as it does for them).
    """
    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise ConfigurationError(f"--host {host!r} cannot be listened on: {exc.strerror}") from None
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(address)
        except OSError as exc:
            raise ConfigurationError(
                f"--port {port}: cannot listen on {host}:{port} ({exc.strerror or exc}); choose another port, "
                "or --port 0 for any free one"
            ) from None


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


__all__ = ["check_port_free", "serve_until_stopped"]
