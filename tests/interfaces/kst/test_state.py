"""KstClient's getters and setters against the simulated server: joints, TCP, torques, pins, outputs,
the external force at the TCP, round trips, and the joints of a control cycle taken from the streamed reply."""

from __future__ import annotations

import time

import numpy as np
import pytest
from kst_helpers import Taps, make_twin, settle

import safecobot as sc
from safecobot import robots
from safecobot.errors import InputValueError
from safecobot.interfaces.kst import KstClient, KstServer

pytestmark = pytest.mark.sockets

Q = robots.HOME


def test_getters_and_setters(client, twin):
    m = client.model
    q = client.getJointsPos()
    T = client.getEEFPos()
    np.testing.assert_allclose(T, sc.kinematics.tcp_pose(m, q), atol=1e-6)
    np.testing.assert_allclose(client.getEEFCartesianPosition(), T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(client.getEEFOrientationR(), T[:3, :3], atol=1e-9)
    quat = client.getEEFOrientationQuat()
    assert quat.shape == (4,) and quat[0] >= 0 and abs(np.linalg.norm(quat) - 1) < 1e-12
    assert client.getEEF_Force().shape == (3,) and client.getEEF_Moment().shape == (3,)
    tau = client.getJointsMeasuredTorques()
    np.testing.assert_allclose(tau, sc.dynamics.gravity_torques(m, q), atol=2.0)
    assert client.getMeasuredTorqueAtJoint(2) == pytest.approx(tau[1], abs=0.5)
    assert abs(client.getExternalTorqueAtJoint(2)) < 1.0
    assert np.abs(client.getJointsExternalTorques()).max() < 1.0
    for pin in (3, 4, 10, 13, 16):
        assert getattr(client, f"getPin{pin}State")() is True
    for name in ("setBlueOn", "setBlueOff", "setPin1On", "setPin2On", "setPin11On", "setPin12On"):
        getattr(client, name)()
    time.sleep(0.01)
    assert twin.digital_outputs[:4].all()
    client.set_digital_output(1, False)
    client.setPin1Off(), client.setPin11Off(), client.setPin12Off()
    assert not twin.digital_outputs[:4].any()
    with pytest.raises(InputValueError, match=r"joint number must be an int 1\.\.7"):
        client.getMeasuredTorqueAtJoint(8)
    with pytest.raises(InputValueError, match=r"digital output index must be 0\.\.3"):
        client.set_digital_output(4, True)
    with pytest.raises(InputValueError, match="flange inputs"):
        client.input_pin(5)


def test_external_force_is_reported_at_the_tcp_in_the_tcp_frame():
    taps = Taps()
    twin = make_twin(hooks=(taps,))
    push = np.array([10.0, 0.0, -20.0])  # world frame, on the tool body
    taps.pulses = [(0.0, 1e9, push)]
    with KstServer(twin, port=0) as srv, KstClient(*srv.address, model=twin.model, ack_delay=0.0) as c:
        t0 = srv.controller.snapshot().time
        settle(srv.controller.snapshot, lambda s: s.time >= t0 + 0.3)  # 0.3 s of controller time under the push
        R = c.getEEFPos()[:3, :3]
        f = c.getEEF_Force()
        np.testing.assert_allclose(f, R.T @ push, atol=1.0)
        tau = c.getJointsExternalTorques()
        assert np.abs(tau).max() > 1.0
        w = c.flange_wrench()  # what the flange exerts on the tool: minus the external wrench
        np.testing.assert_allclose(w[:3], -(R.T @ push), atol=1.0)


def test_a_control_cycle_takes_the_joints_from_the_streamed_reply(server, twin):
    """Within a cycle (two periods of the streamed target's reply) joint_positions() costs no request;
    an older reply, or no stream, asks the server. A 50 ms period keeps the test independent of load."""
    with KstClient(*server.address, model=twin.model, timeout=2.0, ack_delay=0.0, period=0.05) as c:
        c.start_joint_servo()
        q = c.joint_positions()
        c.command_joint_positions(q)
        c.step()  # the reply carried the joints, then it waited 50 ms at most
        n = c.requests
        np.testing.assert_array_equal(c.joint_positions(), c.latest_joint_positions())
        assert c.requests == n  # this cycle's measurement, no round trip
        time.sleep(0.11)
        q_now = c.joint_positions()
        assert c.requests == n + 1  # two periods later: asked again
        np.testing.assert_allclose(q_now, q, atol=1e-3)
        c.stop_servo()
        n = c.requests
        c.joint_positions()
        assert c.requests == n + 1  # no stream: always asked
