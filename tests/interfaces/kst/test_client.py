"""KstClient, the public class: the Robot protocol, its settings (typed errors), the tool sent on connect,
and a reconnect after a client dropped."""

from __future__ import annotations

import numpy as np
import pytest
from kst_helpers import ScriptedPeer, peer_lines, settle

from safecobot import robots
from safecobot.errors import ConfigurationError
from safecobot.interfaces.kst import KST_NAMES, KstClient
from safecobot.robots import Robot

pytestmark = pytest.mark.sockets

Q = robots.HOME


def test_client_implements_the_robot_protocol(client):
    assert isinstance(client, Robot)
    assert client.period == 1e-3 and client.model.n == 7


def test_reconnect_after_the_client_drops(server, twin):
    c = KstClient(*server.address, model=twin.model, ack_delay=0.0)
    c.realTime_startDirectServoJoints()
    c._sock.close()  # the process dies: no end, no stop
    c._sock = None
    settle(lambda: server.connected, lambda connected: not connected)  # the server noticed the drop
    with KstClient(*server.address, model=twin.model, ack_delay=0.0) as c2:
        assert c2.movePTPJointSpace(Q + 0.02, 1.0) is True
    assert server.sessions == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(host=""), "the KST host must be"),
        (dict(host=None), "the KST host must be"),
        (dict(port=0), "the KST port must be"),
        (dict(port=70000), "the KST port must be"),
        (dict(port="30001"), "the KST port must be"),
        (dict(port=True), "the KST port must be"),
        (dict(model=robots.planar(3)), "KST drives 7-joint robots"),
        (dict(model="iiwa14"), "model must be a RobotModel"),
        (dict(timeout=0.0), "timeout must be a finite number > 0 s"),
        (dict(motion_timeout=float("inf")), "motion_timeout must be a finite number > 0 s"),
        (dict(period=-1e-3), "period must be a finite number > 0 s"),
        (dict(stale_after=float("nan")), "stale_after must be a finite number > 0 s"),
        (dict(timeout=True), "timeout must be a finite number > 0 s"),
        (dict(ack_delay=-0.001), "ack_delay must be a finite number >= 0 s"),
    ],
)
def test_settings_are_checked_before_connecting(kwargs, match):
    args = dict(host="127.0.0.1", port=30001) | kwargs
    with pytest.raises(ConfigurationError, match=match):
        KstClient(args.pop("host"), args.pop("port"), connect=False, **args)


def test_a_model_with_a_tool_sends_it_on_connect_and_the_kst_names_are_listed():
    tool = np.eye(4)
    tool[2, 3] = 0.1  # 10 cm along the flange's z
    peer = ScriptedPeer()
    c = KstClient(*peer.address, model=robots.iiwa14().with_tool(tool), ack_delay=0.0)
    try:
        assert peer_lines(peer, 1) == ["TFtrans_0.0_0.0_100.0_0.0_0.0_0.0"]  # mm, rad, as the server reads it
        np.testing.assert_array_equal(c.model.tool, tool)
    finally:
        c.close()
        peer.close()
    assert "movePTPJointSpace" in KST_NAMES and "gen_MassMatrix" in KST_NAMES and len(KST_NAMES) == 119
    assert all(not n.startswith("_") and any(ch.isupper() for ch in n) for n in KST_NAMES)
