"""KstClient's physical interaction against the simulated server: hand guiding, the double hit on the tool,
and a line that waits for a double hit after a contact stopped it."""

from __future__ import annotations

import numpy as np
import pytest
from kst_helpers import Taps, make_twin

from safecobot.errors import ConfigurationError
from safecobot.interfaces.kst import KstClient, KstServer

pytestmark = pytest.mark.sockets


def test_hand_guiding_commands(client):
    client.startHandGuiding()
    client.startPreciseHandGuiding(0.5, [0, 0, 0.1])
    with pytest.raises(ConfigurationError, match=r"within 0\.5 m of the flange"):
        client.startPreciseHandGuiding(0.5, [0, 0, 0.8])


def test_double_hit_on_the_twin():
    taps = Taps()
    twin = make_twin(hooks=(taps,))
    with KstServer(twin, port=0) as srv, KstClient(*srv.address, model=twin.model, ack_delay=0.0) as c:
        called = []
        assert c.performEventFunctionAtDoubleHit(timeout=0.3) is False  # nobody taps
        t = twin.time() + 0.3
        down = np.array([0.0, 0.0, -30.0])
        taps.pulses = [(t, t + 0.08, down), (t + 0.35, t + 0.43, down)]
        assert c.performEventFunctionAtDoubleHit(lambda: called.append(1), timeout=3.0) is True
        assert called == [1]


@pytest.mark.parametrize("second_tap_s", [0.08, 0.35])
def test_line_waits_for_a_double_hit_after_contact(second_tap_s):
    """A contact 0.2 s into a 4 cm line stops it; two taps once the arm rests again resume it. A
    second tap held 0.35 s: a line resumed on its rising edge would stop on the hand again and
    wait for a double hit that never comes; it resumes once the hand is off the tool."""
    taps = Taps()
    twin = make_twin(hooks=(taps,))
    with KstServer(twin, port=0) as srv, KstClient(*srv.address, model=twin.model, ack_delay=0.0) as c:
        T = c.getEEFPos()
        T[0, 3] += 0.04
        push = np.array([0.0, 0.0, -60.0])
        taps.on_motion = True
        taps.pulses = [(0.2, 0.35, push)]
        taps.after_rest = [(0.3, 0.38, push * 0.5), (0.6, 0.6 + second_tap_s, push * 0.5)]
        done = c.moveWaitForDTWhenInterrupted(T, 0.03, torque_limit=8.0, timeout=5.0)
        assert done is True and taps.t_rest is not None
        np.testing.assert_allclose(c.getEEFPos()[:3, 3], T[:3, 3], atol=1.5e-3)
