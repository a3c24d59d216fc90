"""What every simulated TCP device of the project does the same way: block until stopped, be a context."""

from __future__ import annotations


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
