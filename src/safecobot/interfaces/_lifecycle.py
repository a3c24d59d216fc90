"""What every simulated TCP device of the project does the same way: block until stopped, be a context."""

from __future__ import annotations

import socket


def bind_listener(address: tuple[str, int], backlog: int) -> socket.socket:
    """A listening TCP socket on ``address`` (SO_REUSEADDR); OSError (port in use ...) closes it first."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind(address)
    except OSError:
        listener.close()
        raise
    listener.listen(backlog)
    return listener


class ServerLifecycle:
    """Mixin for servers with ``start() -> self``, ``stop()`` and a ``threading.Event`` ``_stop``."""

    def serve_forever(self) -> None:
        """Start if needed and block until :meth:`stop` is called (from another thread) or Ctrl-C."""
        self.start()
        try:
            while not self._stop.wait(0.2):
                pass
        finally:
            self.stop()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
