"""Fixtures of the KST tests: the twin behind a simulated server on a free loopback port, clients,
and raw sockets (helpers live in ``kst_helpers``, importable from every test module here)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from kst_helpers import make_twin

from safecobot.interfaces.kst import KstClient, KstServer


@pytest.fixture
def twin():
    return make_twin()


@pytest.fixture
def server(twin):
    with KstServer(twin, port=0) as srv:
        yield srv


@pytest.fixture
def client(server, twin):
    c = KstClient(*server.address, model=twin.model, timeout=2.0, ack_delay=0.0)
    yield c
    c.close()
