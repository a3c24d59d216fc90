"""KstClient against the simulated server over loopback: every method group, the Robot protocol,
limits checked before sending, timeouts with typed errors and resynchronisation, a 1 kHz soak."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from kst_helpers import executed_velocity, make_twin, settle

import safecobot as sc
from safecobot import robots
from safecobot.errors import (
    ConnectionClosedError,
    DeviceTimeoutError,
    JointLimitError,
    KstNakError,
    KstStateError,
    ModelError,
    StaleFeedbackError,
)
from safecobot.interfaces import Robot
from safecobot.interfaces.kst import KST_NAMES, KstClient, KstServer

Q = robots.HOME


def test_client_implements_the_robot_protocol(client):
    assert isinstance(client, Robot)
    assert client.period == 1e-3 and client.model.n == 7


def test_kst_names_are_aliases(client):
    for name in (
        "net_establishConnection",
        "net_turnOffServer",
        "net_pingIIWA",
        "net_updateDelay",
        "realTime_startDirectServoJoints",
        "realTime_stopDirectServoJoints",
        "realTime_startImpedanceJoints",
        "realTime_stopImpedanceJoints",
        "realTime_startDirectServoCartesian",
        "realTime_startVelControlJoints",
        "realTime_moveOnPathInJointSpace",
        "sendJointsPositions",
        "sendJointsPositionsExTorque",
        "sendJointsPositionsMTorque",
        "sendJointsPositionsGetActualJpos",
        "sendEEfPosition",
        "sendEEfPositionExTorque",
        "sendEEfPositionMTorque",
        "sendJointsVelocities",
        "sendJointsVelocitiesExTorques",
        "sendJointsVelocitiesMTorques",
        "sendJointsVelocitiesGetActualJpos",
        "sendJointsVelocitiesGetActualEEfPos",
        "movePTPJointSpace",
        "movePTPLineEEF",
        "movePTPHomeJointSpace",
        "movePTPTransportPositionJointSpace",
        "movePTPLineEefRelBase",
        "movePTPLineEefRelEef",
        "movePTPCirc1OrientationInterpolation",
        "movePTPArc_AC",
        "movePTPArcXY_AC",
        "movePTPArcXZ_AC",
        "movePTPArcYZ_AC",
        "movePTPEllipseXY",
        "movePTPEllipseXZ",
        "movePTPEllipseYZ",
        "nonBlocking_isGoalReached",
        "nonBlocking_movePTPArcXY_AC",
        "nonBlocking_movePTPArcXZ_AC",
        "nonBlocking_movePTPArcYZ_AC",
        "nonBlocking_movePTPArc_AC",
        "nonBlocking_movePTPCirc1OrientationInterpolation",
        "nonBlocking_movePTPHomeJointSpace",
        "nonBlocking_movePTPJointSpace",
        "nonBlocking_movePTPLineEEF",
        "nonBlocking_movePTPTransportPositionJointSpace",
        "movePTP_ConditionalTorque_ArcXY_AC",
        "movePTP_ConditionalTorque_ArcXZ_AC",
        "movePTP_ConditionalTorque_ArcYZ_AC",
        "movePTP_ConditionalTorque_Circ1OrientationInterpolation",
        "movePTP_ConditionalTorque_HomeJointSpace",
        "movePTP_ConditionalTorque_JointSpace",
        "movePTP_ConditionalTorque_LineEEF",
        "movePTP_ConditionalTorque_LineEefRelBase",
        "movePTP_ConditionalTorque_TransportPositionJointSpace",
        "setBlueOff",
        "setBlueOn",
        "setPin1Off",
        "setPin1On",
        "setPin2Off",
        "setPin2On",
        "setPin11Off",
        "setPin11On",
        "setPin12Off",
        "setPin12On",
        "getEEF_Force",
        "getEEF_Moment",
        "getEEFCartesianOrientation",
        "getEEFCartesianPosition",
        "getEEFPos",
        "getJointsExternalTorques",
        "getJointsMeasuredTorques",
        "getJointsPos",
        "getMeasuredTorqueAtJoint",
        "getExternalTorqueAtJoint",
        "getEEFOrientationR",
        "getEEFOrientationQuat",
        "getPin3State",
        "getPin4State",
        "getPin10State",
        "getPin13State",
        "getPin16State",
        "gen_DirectKinematics",
        "gen_partialJacobeian",
        "gen_InverseKinematics",
        "gen_MassMatrix",
        "gen_CoriolisMatrix",
        "gen_CentrifugalMatrix",
        "gen_GravityVector",
        "gen_InverseDynamics",
        "gen_DirectDynamics",
        "gen_NullSpaceMatrix",
        "startHandGuiding",
        "startPreciseHandGuiding",
        "performEventFunctionAtDoubleHit",
        "eventFunctionAtDoubleHit",
        "moveWaitForDTWhenInterrupted",
        # iiwaPy3 spellings
        "movePTPCirc1OrintationInter",
        "getEEFCartizianPosition",
        "getEEFCartizianOrientation",
        "sendJointsPositionsGetMTorque",
        "sendJointsPositionsGetExTorque",
        "sendJointsPositionsGetActualEEFpos",
        "sendJointsPositionsGetEEF_Force_rel_EEF",
        "sendEEfPositionGetExTorque",
        "sendEEfPositionGetActualJpos",
        "sendEEfPositionGetActualEEFpos",
        "sendEEfPositionGetEEF_Force_rel_EEF",
        "sendEEfPositionGetMTorque",
        "preciseHandGuiding",
        "close",
    ):
        assert callable(getattr(client, name)), name
    assert "movePTPJointSpace" in KST_NAMES


def test_networking(client, server):
    assert 0 < client.ping() < np.inf  # answered (a late reply raises DeviceTimeoutError)
    delays = client.net_updateDelay(20)
    assert delays.shape == (20,) and np.all(delays > 0)
    client.net_turnOffServer()
    assert not client.connected
    settle(lambda: server.connected, lambda connected: not connected)  # it serves one client at a time
    client.net_establishConnection()
    np.testing.assert_allclose(client.getJointsPos(), Q, atol=1e-3)
    client.disconnect()  # leave without end: the server waits for the next client
    settle(lambda: server.connected, lambda connected: not connected)
    with KstClient(*server.address, model=client.model, ack_delay=0.0) as c2:
        assert c2.getJointsPos().shape == (7,)
    assert server.sessions == 3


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
    with pytest.raises(ModelError):
        client.getMeasuredTorqueAtJoint(8)


def test_joint_ptp_blocking_and_non_blocking(client):
    target = Q + np.array([0.2, -0.1, 0.1, 0.1, 0.0, -0.1, 0.2])
    assert client.movePTPJointSpace(target, 0.8) is True
    np.testing.assert_allclose(client.getJointsPos(), target, atol=np.radians(0.1))
    assert client.nonBlocking_movePTPJointSpace(Q, 0.8) is None
    polls, seen = 0, []
    while not client.nonBlocking_isGoalReached():
        seen.append(client.getJointsPos()[0])  # always answered, also during the motion
        polls += 1
        time.sleep(0.02)
    assert polls > 3 and seen[0] > seen[-1]
    np.testing.assert_allclose(client.getJointsPos(), Q, atol=np.radians(0.1))
    with pytest.raises(JointLimitError):
        client.movePTPJointSpace([3.0, 0, 0, 0, 0, 0, 0], 0.5)
    with pytest.raises(ModelError):
        client.movePTPJointSpace(Q, 1.5)


def test_home_and_transport(client):
    client.nonBlocking_movePTPHomeJointSpace(1.0)
    with pytest.raises(KstStateError):
        client.getEEFPos()  # the server would answer only after the motion
    with pytest.raises(KstStateError):
        client.setBlueOn()
    assert client.wait_motion() is True
    np.testing.assert_allclose(client.getJointsPos(), np.zeros(7), atol=np.radians(0.1))
    assert client.movePTPTransportPositionJointSpace(1.0) is True
    np.testing.assert_allclose(client.getJointsPos(), np.deg2rad([0, 25, 0, 90, 0, 0, 0]), atol=np.radians(0.1))


def test_cartesian_ptp_motions(client):
    T0 = client.getEEFPos()
    T1 = T0.copy()
    T1[:3, 3] += (0.03, -0.02, -0.04)
    assert client.movePTPLineEEF(T1, 0.2) is True
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], T1[:3, 3], atol=1e-3)
    client.movePTPLineEefRelBase([0.0, 0.03, 0.0], 0.2)
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], T1[:3, 3] + (0, 0.03, 0), atol=1e-3)
    Tb = client.getEEFPos()
    client.movePTPLineEefRelEef([0.0, 0.0, 0.02], 0.2)
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], Tb[:3, 3] + Tb[:3, 2] * 0.02, atol=1e-3)
    # circle through a via point back near the start
    Tc = client.getEEFPos()
    via, end = Tc.copy(), Tc.copy()
    via[:3, 3] += (0.03, 0.03, 0.0)
    end[:3, 3] += (0.06, 0.0, 0.0)
    assert client.movePTPCirc1OrintationInter(via, end, 0.2) is True
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], end[:3, 3], atol=1e-3)
    # arcs
    Ta = client.getEEFPos()
    client.movePTPArcXY_AC(np.pi / 2, Ta[:2, 3] + (0.04, 0.0), 0.2)
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], Ta[:3, 3] + (0.04, -0.04, 0), atol=1.5e-3)
    Ta = client.getEEFPos()
    client.nonBlocking_movePTPArcYZ_AC(-np.pi / 2, Ta[[1, 2], 3] + (0.0, 0.03), 0.2)
    assert client.wait_motion()
    client.movePTPArc_AC(np.pi / 3, Ta[:3, 3] + (0.0, 0.0, 0.03), (1, 0, 0), 0.2)
    with pytest.raises(ModelError):
        client.movePTPLineEEF(_pose_mm(T0), 0.1)  # mm by mistake
    with pytest.raises(ModelError):
        client.movePTPLineEEF(T0, 30.0)  # mm/s by mistake


def _pose_mm(T):
    T = T.copy()
    T[:3, 3] *= 1000.0
    return T


def test_ellipse(client):
    T0 = client.getEEFPos()
    client.movePTPEllipseXZ((0.02, 0.01), 0.1)
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], T0[:3, 3], atol=2e-3)


def test_torque_conditional_motions(client):
    assert client.movePTP_ConditionalTorque_JointSpace(Q + 0.05, 1.0, {2: (-300.0, 300.0)}) is True
    q0 = client.getJointsPos()
    # joint 2's external torque is about 0, never in [50, 60]: the motion is interrupted at once
    assert client.movePTP_ConditionalTorque_JointSpace(Q - 0.2, 1.0, [(2, 50.0, 60.0)]) is False
    assert np.abs(client.getJointsPos() - q0).max() < 0.05
    T = client.getEEFPos()
    T[2, 3] -= 0.02
    assert client.movePTP_ConditionalTorque_LineEEF(T, 0.2, {1: (-300, 300)}) is True
    assert client.movePTP_ConditionalTorque_LineEefRelBase([0, 0, 0.02], 0.2, {1: (-300, 300)}) is True
    Ta = client.getEEFPos()
    assert client.movePTP_ConditionalTorque_ArcXY_AC(np.pi / 4, Ta[:2, 3] + (0.03, 0), 0.2, {1: (-300, 300)}) is True
    np.testing.assert_allclose(
        client.getEEFPos()[:3, 3],
        Ta[:3, 3] + 0.03 * np.array([1 - np.cos(np.pi / 4), -np.sin(np.pi / 4), 0]),
        atol=1.5e-3,
    )


def test_joint_streaming_with_every_feedback(client):
    client.realTime_startDirectServoJoints()
    q = client.getJointsPos()
    with pytest.raises(KstStateError):
        client.getEEFPos()
    for k in range(150):
        q = q.copy()
        q[6] += 0.0005
        fb = client.sendJointsPositionsGetActualJpos(q)
    assert fb.shape == (7,)
    # the targets went out faster than the robot follows (and the server lags under load): hold the last one
    fb = settle(lambda: client.sendJointsPositionsGetActualJpos(q), lambda fb: np.abs(fb - q).max() < 2e-4)
    np.testing.assert_allclose(fb, Q + [0, 0, 0, 0, 0, 0, 0.075], atol=2e-4)  # joint 7 moved, the others held
    assert client.sendJointsPositions(q) is None
    assert client.sendJointsPositionsMTorque(q).shape == (7,)
    assert client.sendJointsPositionsExTorque(q).shape == (7,)
    assert client.sendJointsPositionsGetActualEEFpos(q).shape == (4, 4)
    assert client.sendJointsPositionsGetEEF_Force_rel_EEF(q).shape == (3,)
    assert client.send_joint_positions(q, feedback="none") is None  # jf_: no reply
    assert client.measured_torques().shape == (7,)  # through the streaming channel
    with pytest.raises(JointLimitError):
        client.sendJointsPositions(q + np.array([0.3, 0, 0, 0, 0, 0, 0]))  # a jump above the speed limit
    client.realTime_stopDirectServoJoints()
    assert client.mode == "idle"
    assert client.getEEFPos().shape == (4, 4)


def test_cartesian_streaming_with_every_feedback(client):
    T = T0 = client.getEEFPos()
    client.realTime_startDirectServoCartesian()
    for k in range(100):
        T = T.copy()
        T[2, 3] -= 0.0001
        pose = client.sendEEfPositionGetActualEEFpos(T)
    assert pose.shape == (4, 4)
    pose = settle(
        lambda: client.sendEEfPositionGetActualEEFpos(T),  # hold the last target until it is reached
        lambda p: np.abs(p[:3, 3] - T[:3, 3]).max() < 1e-4 and np.abs(p[:3, :3] - T[:3, :3]).max() < 1e-3,
    )
    np.testing.assert_allclose(pose[:3, 3], T0[:3, 3] + (0, 0, -0.01), atol=1e-4)  # 1 cm down, in metres
    np.testing.assert_allclose(pose[:3, :3], T0[:3, :3], atol=1e-3)
    assert client.sendEEfPosition(T) is None
    assert client.sendEEfPositionGetActualJpos(T).shape == (7,)
    assert client.sendEEfPositionExTorque(T).shape == (7,)
    assert client.sendEEfPositionMTorque(T).shape == (7,)
    assert client.sendEEfPositionGetEEF_Force_rel_EEF(T).shape == (3,)
    client.realTime_stopDirectServoCartesian()


def test_velocity_streaming_with_every_feedback(client, server):
    client.realTime_startVelControlJoints()
    v = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    q0 = client.sendJointsVelocitiesGetActualJpos(v)
    np.testing.assert_array_equal(server.controller.joint_velocity, v)  # arrived in rad/s, in joint order
    q1 = settle(lambda: client.sendJointsVelocitiesGetActualJpos(v), lambda q: q[6] - q0[6] > 0.03)
    np.testing.assert_allclose(q1[:6], q0[:6], atol=1e-3)  # only joint 7 turns, forward
    # the rate in the controller's own time: how much wall time that takes depends on the machine's load
    np.testing.assert_allclose(executed_velocity(server.controller), v, atol=2e-3)
    assert client.sendJointsVelocitiesExTorques(v).shape == (7,)
    assert client.sendJointsVelocitiesMTorques(v).shape == (7,)
    assert client.sendJointsVelocitiesGetActualEEfPos(v).shape == (4, 4)
    assert client.sendJointsVelocities(np.zeros(7)) is None
    with pytest.raises(JointLimitError):
        client.sendJointsVelocities([5.0, 0, 0, 0, 0, 0, 0])
    client.realTime_stopVelControlJoints()


def test_impedance_streaming_reads_both_dones(client):
    client.realTime_startImpedanceJoints(1.0, [0, 0, 0.05], 900, 80, 50)
    q = client.getJointsPos()
    for _ in range(20):
        q = q.copy()
        q[0] += 0.001
        client.sendJointsPositions(q)
        time.sleep(0.005)
    client.realTime_stopImpedanceJoints()
    assert client.movePTPJointSpace(Q, 1.0) is True  # not shifted by a stale done
    np.testing.assert_allclose(client.getJointsPos(), Q, atol=np.radians(0.1))
    with pytest.raises(ModelError):
        client.realTime_startImpedanceJoints(20.0, [0, 0, 0], 900, 80, 50)


def test_path_streaming(client, server):
    path = Q + np.outer(np.linspace(0, 0.05, 50), np.ones(7))
    client.realTime_moveOnPathInJointSpace(path, 0.004)
    assert client.mode == "idle"
    np.testing.assert_allclose(server.controller.joint_target, path[-1], rtol=0, atol=1e-12)  # the whole path went out
    # the stop leaves the robot where it got to, which depends on how fast the server ran: somewhere along the path
    dq = client.getJointsPos() - Q
    assert dq[0] > 0 and np.all(dq > -1e-3) and np.all(dq < 0.05 + 1e-3), dq


def _loop_step(client, q, prev):
    """One Robot-protocol cycle holding target ``q``: command, step, read the feedback and the velocity.

    Returns (sample, checked): ``sample`` = (feedback, step start, step end) when nothing else was received
    since the step (None after a stall longer than ``stale_after``: the feedback is then legitimately stale,
    or ``joint_velocities`` refreshes it), ``checked`` = 1 when a velocity estimate was checked against a
    position change. ``joint_velocities()`` must be the difference of the two newest feedbacks (joint by
    joint, same sign) divided by a time between their replies, which lies within the two steps' brackets:
    an exact relation, whatever the pace of the client or the server.
    """
    client.command_joint_positions(q)
    start = time.monotonic()
    client.step()
    end = time.monotonic()
    try:
        fb = client.latest_joint_positions()
    except StaleFeedbackError:
        assert time.monotonic() - start > client.stale_after  # only a stall makes a fresh reply stale
        return None, 0
    v = client.joint_velocities()
    if time.monotonic() - start > client.stale_after:
        return None, 0  # joint_velocities() may have asked again: not the pair we know
    if prev is None:
        return (fb, start, end), 0
    fb0, start0, end0 = prev
    dq = fb - fb0
    if not dq.any():
        assert not v.any(), (v, dq)  # no motion between the two replies: zero velocity
        return (fb, start, end), 0
    j = int(np.argmax(np.abs(dq)))
    dt = dq[j] / v[j]  # the time the client divided by
    assert start - end0 - 1e-9 <= dt <= max(end - start0, 1e-6) + 1e-9, (dt, start - end0, end - start0)
    np.testing.assert_allclose(v * dt, dq, rtol=1e-9, atol=1e-15)  # every joint, in order, same sign
    return (fb, start, end), int(dq[0] > 0)


def test_robot_protocol_control_loop(client):
    """The Robot protocol's loop (command_joint_positions + step at 1 kHz) drives the simulated robot over
    the socket: it ends at the commanded joint target, and its velocity estimate follows the reported
    positions. Nothing assumes that the server keeps pace (it lags on a loaded machine): the target is
    awaited, and the velocity is checked against the positions and the times the client itself saw."""
    q0 = client.joint_positions()
    np.testing.assert_allclose(q0, Q, atol=1e-3)
    q, prev, moving = q0.copy(), None, 0
    for k in range(200):  # a ramp of joint 1 at 0.4 rad/s, the other joints held
        q = q.copy()
        q[0] += 0.0004
        prev, checked = _loop_step(client, q, prev)
        moving += checked
    assert client.mode == "servo_joints"
    assert q[0] - q0[0] == pytest.approx(0.08)
    deadline = time.monotonic() + 30.0  # generous, no timing bound: the server may lag, it must get there
    while prev is None or np.abs(prev[0] - q).max() >= 2e-4:  # hold the target until the robot is there
        assert time.monotonic() < deadline, f"off the target by {None if prev is None else prev[0] - q}"
        prev, checked = _loop_step(client, q, prev)
        moving += checked
    np.testing.assert_allclose(prev[0], q, atol=2e-4)  # joint 1 moved by 0.08 rad, the others did not
    assert moving > 0  # the velocity checks saw joint 1 move forward
    assert client.measured_torques().shape == (7,)
    wrench = client.flange_wrench()
    assert wrench.shape == (6,) and np.isfinite(wrench).all()
    assert client.time() > 0.1  # 200 paced steps: at least 0.2 s since the connection opened
    client.command_joint_velocities(np.zeros(7))
    assert client.mode == "velocity"
    client.step()
    client.stop_servo()
    time.sleep(0.15)
    with pytest.raises(StaleFeedbackError):
        client.latest_joint_positions()
    with pytest.raises(JointLimitError):
        client.command_joint_velocities([0, 0, 0, 0, 0, 0, 9.0])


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


def test_general_purpose_uses_safecobot_models(client):
    m = client.model
    q, qd = Q + 0.1, np.full(7, 0.2)
    T, J = client.gen_DirectKinematics(q)
    np.testing.assert_allclose(T, sc.kinematics.tcp_pose(m, q))
    np.testing.assert_allclose(J, sc.kinematics.jacobian(m, q))
    np.testing.assert_allclose(
        client.gen_partialJacobeian(q, 4, [0, 0, 0.1]), sc.kinematics.jacobian(m, q, link=4, point=[0, 0, 0.1])
    )
    r = client.gen_InverseKinematics(Q, T)
    assert r.success
    M = client.gen_MassMatrix(q)
    np.testing.assert_allclose(M, sc.dynamics.mass_matrix(m, q))
    C = client.gen_CoriolisMatrix(q, qd)
    Cc = client.gen_CentrifugalMatrix(q)
    G = sc.dynamics.christoffel(m, q)
    np.testing.assert_allclose(Cc @ qd**2, np.einsum("kii,i->k", G, qd**2), atol=1e-12)
    g = client.gen_GravityVector(q)
    tau = client.gen_InverseDynamics(q, qd, np.zeros(7))
    np.testing.assert_allclose(tau, C @ qd + g, atol=1e-9)
    np.testing.assert_allclose(client.gen_DirectDynamics(q, qd, tau), np.zeros(7), atol=1e-8)
    N = client.gen_NullSpaceMatrix(q)
    np.testing.assert_allclose(J @ N, 0, atol=1e-9)


def test_hand_guiding_commands(client):
    client.startHandGuiding()
    client.startPreciseHandGuiding(0.5, [0, 0, 0.1])
    with pytest.raises(ModelError):
        client.startPreciseHandGuiding(0.5, [0, 0, 0.8])


class _Taps:
    """A twin hook: force pulses on the tool body, at sim times set by the test, or (``on_motion``) at
    offsets from the moment the robot starts moving; ``after_rest`` pulses at offsets from the
    moment the arm is at rest again after the last of those (the operator taps once the robot has
    stopped, not at a fixed time that a slow stop could overrun)."""

    def __init__(self) -> None:
        self.pulses: list[tuple[float, float, np.ndarray]] = []
        self.after_rest: list[tuple[float, float, np.ndarray]] = []
        self.on_motion = False
        self.t_motion: float | None = None
        self.t_rest: float | None = None
        self.body = None

    def __call__(self, data, t: float) -> None:
        if self.body is None:
            import mujoco

            self.body = mujoco.mj_name2id(data.model, mujoco.mjtObj.mjOBJ_BODY, "tool")
        t0 = 0.0
        if self.on_motion:
            if self.t_motion is None and np.abs(data.qvel[:7]).max() > 0.01:
                self.t_motion = t
            if self.t_motion is None:
                data.xfrc_applied[self.body, :3] = 0.0
                return
            t0 = self.t_motion
        f = np.zeros(3)
        for a, b, force in self.pulses:
            if t0 + a <= t < t0 + b:
                f = force
        if self.after_rest:
            end = t0 + max((b for _, b, _ in self.pulses), default=0.0)
            if self.t_rest is None and t > end and np.abs(data.qvel[:7]).max() < 1e-3:
                self.t_rest = t
            for a, b, force in self.after_rest if self.t_rest is not None else ():
                if self.t_rest + a <= t < self.t_rest + b:
                    f = force
        data.xfrc_applied[self.body, :3] = f


def test_double_hit_on_the_twin():
    taps = _Taps()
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
    taps = _Taps()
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


def test_streaming_soak_1khz_zero_lost_replies(client):
    """About 2.5 s of 1 kHz-paced joint streaming with feedback: every request answered, in order."""
    client.realTime_startDirectServoJoints()
    q = client.getJointsPos()
    n, lost, t0 = 2500, 0, time.perf_counter()
    nxt = t0
    rtts = []
    for k in range(n):
        q = q.copy()
        q[0] = Q[0] + 0.05 * np.sin(2 * np.pi * 0.5 * k * 1e-3)
        t = time.perf_counter()
        try:
            fb = client.sendJointsPositionsGetActualJpos(q)
        except DeviceTimeoutError:
            lost += 1
            continue
        rtts.append(time.perf_counter() - t)
        assert fb.shape == (7,)
        nxt += 1e-3
        pause = nxt - time.perf_counter()
        if pause > 0:
            time.sleep(pause)
    elapsed = time.perf_counter() - t0
    client.realTime_stopDirectServoJoints()
    assert lost == 0 and client.timeouts == 0 and len(rtts) == n
    assert elapsed > 0.9 * n * 1e-3  # it was paced, not bunched (latency figures: `safecobot bench kst`)


def test_reconnect_after_the_client_drops(server, twin):
    c = KstClient(*server.address, model=twin.model, ack_delay=0.0)
    c.realTime_startDirectServoJoints()
    c._sock.close()  # the process dies: no end, no stop
    c._sock = None
    settle(lambda: server.connected, lambda connected: not connected)  # the server noticed the drop
    with KstClient(*server.address, model=twin.model, ack_delay=0.0) as c2:
        assert c2.movePTPJointSpace(Q + 0.02, 1.0) is True
    assert server.sessions == 2


def test_connect_errors_are_typed():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(ConnectionClosedError):
        KstClient("127.0.0.1", port, timeout=0.5)
    for host, bad_port, what in (
        ("", 30001, "host"),
        (None, 30001, "host"),
        ("127.0.0.1", 0, "port"),
        ("127.0.0.1", 70000, "port"),
        ("127.0.0.1", "30001", "port"),
        ("127.0.0.1", True, "port"),
    ):
        with pytest.raises(ModelError, match=f"the KST {what} must be"):
            KstClient(host, bad_port, connect=False)


class _SlowPeer:
    """A peer that answers every line with a joint vector of its count; the first answer waits until the
    test sets ``release`` (a laggy controller whose reply comes only after the client gave up: no race)."""

    def __init__(self) -> None:
        self.release = threading.Event()
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.address = self.listener.getsockname()
        self.count = 0
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        conn, _ = self.listener.accept()
        buf = b""
        while True:
            try:
                data = conn.recv(4096)
            except OSError:
                return
            if not data:
                return
            buf += data
            while b"\n" in buf:
                _, buf = buf.split(b"\n", 1)
                self.count += 1
                if self.count == 1:
                    self.release.wait(30.0)
                try:
                    conn.sendall(("_".join(f"{self.count}.0" for _ in range(7)) + "_\n").encode())
                except OSError:
                    return


def test_timeout_raises_a_typed_error_then_the_next_request_resynchronises():
    peer = _SlowPeer()
    c = KstClient(*peer.address, timeout=0.1, ack_delay=0.0)
    with pytest.raises(DeviceTimeoutError):
        c.getJointsPos()  # reply 1 is held back
    peer.release.set()  # now it comes, late
    c.timeout = 1.0
    q = c.getJointsPos()  # drains reply 1, probes (reply 2), then asks (reply 3)
    assert c.resyncs == 1
    assert q[0] == 3.0
    c.disconnect()


def test_server_that_closes_raises_connection_closed(server, twin):
    c = KstClient(*server.address, model=twin.model, ack_delay=0.0)
    server.stop()
    with pytest.raises((ConnectionClosedError, DeviceTimeoutError)):
        c.getJointsPos()
    c.disconnect()
    with pytest.raises(ConnectionClosedError):
        c.getJointsPos()


def test_nak_raises_a_typed_error(client):
    with pytest.raises(KstNakError):
        client._values(b"hello\n", 7, "hello")
    assert client.getJointsPos().shape == (7,)


def test_motion_wait_timeout_then_the_motion_still_ends(client):
    client.nonBlocking_movePTPJointSpace(Q + 0.1, 0.5)
    with pytest.raises(DeviceTimeoutError):
        client.wait_motion(timeout=0.05)
    assert client.motion_pending
    assert client.wait_motion() is True
    np.testing.assert_allclose(client.getJointsPos(), Q + 0.1, atol=np.radians(0.1))  # resynchronised first
    assert client.resyncs == 1


def test_external_force_is_reported_at_the_tcp_in_the_tcp_frame():
    taps = _Taps()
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
