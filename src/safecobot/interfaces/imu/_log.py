"""A warning log that a flood of bad datagrams or failed sends cannot turn into a flood of lines."""

from __future__ import annotations

import logging
import time


class ThrottledLog:
    """Log at most one warning per ``interval`` seconds; the next one says how many were held back.

    Parameters
    ----------
    logger : logging.Logger
    interval : float
        Least time between two warnings [s] (host monotonic clock).
    """

    def __init__(self, logger: logging.Logger, interval: float = 1.0) -> None:
        self.logger = logger
        self.interval = float(interval)
        self._last = -float("inf")
        self._held = 0

    def warning(self, message: str, *args) -> None:
        now = time.monotonic()
        if now - self._last < self.interval:
            self._held += 1
            self.logger.debug(message, *args)
            return
        if self._held:
            message += f" ({self._held} similar message(s) held back in the last {self.interval:g} s)"
        self._last, self._held = now, 0
        self.logger.warning(message, *args)
