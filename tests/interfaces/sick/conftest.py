"""Fixtures of the TiM5xx tests (helpers live in ``tim_helpers``, importable from every test module here)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from tim_helpers import FAST_RATE, MovingObject

from safecobot.interfaces.sick import TimServer


@pytest.fixture
def source():
    return MovingObject()


@pytest.fixture
def server(source):
    with TimServer(source, port=0, scan_rate_hz=FAST_RATE) as srv:
        yield srv
