"""What every simulated TCP device of the project does the same way: bind, block until stopped, be a context."""

from __future__ import annotations

import errno
import socket
import threading
from typing import Any, Protocol, TypeVar

from ..errors import ConfigurationError


def check_port(port, what: str = "port") -> int:
    """``port`` as an int in 0..65535 (0: any free port), or ConfigurationError."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ConfigurationError(f"{what} must be an int in 0..65535 (0 for any free port), got {port!r}")
    return int(port)


def bind_error(address: tuple[str, int], exc: OSError, kind: str = "TCP") -> ConfigurationError:
    """The ConfigurationError for a ``bind`` of ``address`` that failed with ``exc`` (chain it ``from exc``)."""
    host, port = address
    if exc.errno == errno.EADDRINUSE:
        why = "the port is in use (another server listens there); choose another port, or 0 for any free one"
    elif exc.errno == errno.EADDRNOTAVAIL:
        why = "that address does not belong to this machine"
    elif exc.errno == errno.EACCES:
        why = "permission denied (ports below 1024 need privileges); choose a port >= 1024, or 0 for any free one"
    elif isinstance(exc, socket.gaierror):
        why = f"the host cannot be resolved ({exc})"
    else:
        why = str(exc)
    return ConfigurationError(f"cannot listen on {kind} {host}:{port}: {why}")


def bind_listener(address: tuple[str, int], backlog: int) -> socket.socket:
    """A listening TCP socket on ``address`` (SO_REUSEADDR); port 0 binds any free port (read it back
    with ``getsockname()``).

    Raises
    ------
    ConfigurationError
        If the address cannot be bound: the port is in use (Linux refuses a second listener even with
        SO_REUSEADDR), the host is not an address of this machine or cannot be resolved, or the port
        needs privileges. The OSError is chained as ``__cause__``.
    """
    host, port = address
    check_port(port)
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind((host, port))
        listener.listen(backlog)
    except OSError as exc:
        listener.close()
        raise bind_error((host, port), exc) from exc
    return listener


class _Server(Protocol):
    _stop: threading.Event

    def start(self) -> Any: ...

    def stop(self) -> None: ...


_S = TypeVar("_S", bound=_Server)


class ServerLifecycle:
    """Mixin for servers with ``start() -> self``, ``stop()`` and a ``threading.Event`` ``_stop``."""

    def serve_forever(self: _Server) -> None:
        """Start if needed and block until :meth:`stop` is called (from another thread) or Ctrl-C."""
        self.start()
        try:
            while not self._stop.wait(0.2):
                pass
        finally:
            self.stop()

    def __enter__(self: _S) -> _S:
        self.start()
        return self

    def __exit__(self: _Server, *exc) -> None:
        self.stop()
