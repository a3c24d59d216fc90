"""The virtual hand: the push profile and what the twin's F/T sensor reads of it."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot.apps.viewer.hand import VirtualHand
from safecobot.errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError


def test_push_profile():
    h = VirtualHand(ramp=0.1)
    assert not h.pushing(0.0) and h.level(0.0) == 0.0
    h.push([0.0, 20.0, 0.0], 1.0, t_now=2.0)
    assert h.level(1.9) == 0.0 and h.level(2.0) == pytest.approx(0.0)
    assert h.level(2.05) == pytest.approx(0.5) and h.level(2.5) == 1.0 and h.level(2.95) == pytest.approx(0.5)
    assert h.pushing(2.99) and not h.pushing(3.01) and h.level(3.01) == 0.0
    h.release()
    assert not h.pushing(2.5) and h.level(2.5) == 0.0


@pytest.mark.parametrize(
    "force, duration, err",
    [
        ([1.0, 2.0], 1.0, InputShapeError),
        ([np.nan, 0, 0], 1.0, NonFiniteError),
        ([1.0, 0, 0], 0.1, InputValueError),
        ([1.0, 0, 0], float("inf"), InputValueError),
    ],
)
def test_bad_push(force, duration, err):
    with pytest.raises(err):
        VirtualHand(ramp=0.1).push(force, duration, 0.0)
    with pytest.raises(NonFiniteError, match="t_now"):
        VirtualHand(ramp=0.1).push([1.0, 0, 0], 1.0, float("nan"))
    with pytest.raises(ConfigurationError, match="ramp"):
        VirtualHand(ramp=0.0)


def test_the_twin_sensor_reads_the_push():
    from safecobot import robots
    from safecobot.sim import TwinRobot

    model = robots.iiwa14("media_flange_electric")
    hand = VirtualHand(ramp=0.05)
    twin = TwinRobot(model, q0=robots.HOME, hooks=(hand.apply,))
    twin.command_joint_positions(robots.HOME)
    twin.step(200)
    w0 = twin.flange_wrench().copy()
    hand.push([0.0, 0.0, -15.0], 0.5, twin.time())
    twin.step(250)
    np.testing.assert_allclose(hand.force, [0.0, 0.0, -15.0])
    assert abs(np.linalg.norm(twin.flange_wrench()[:3] - w0[:3]) - 15.0) < 1.5  # the sensor feels the hand
