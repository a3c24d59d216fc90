"""The background loop a page runs in (a daemon thread) and how it is stopped."""

from __future__ import annotations

import threading


class PageLoop:
    """Mixin: ``_start_loop(target, name)`` runs ``target`` in a daemon thread; :meth:`close` stops it.

    ``target`` must return soon after ``self._stop`` is set.
    """

    _stop: threading.Event
    _thread: threading.Thread | None = None

    def _start_loop(self, target, name: str) -> None:
        self._thread = threading.Thread(target=target, name=name, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
