"""KstClient against the simulated server over loopback: every method group, the Robot protocol,
limits checked before sending, timeouts with typed errors and resynchronisation, a 1 kHz soak."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest
from kst_helpers import make_twin

import safecobot as sc
from safecobot import robots
from safecobot.errors import (ConnectionClosedError, DeviceTimeoutError, JointLimitError, KstNakError, KstStateError,
                              ModelError, StaleFeedbackError)
from safecobot.interfaces import Robot
from safecobot.interfaces.kst import KST_NAMES, KstClient, KstServer

Q = robots.HOME


def test_client_implements_the_robot_protocol(client):
    assert isinstance(client, Robot)
    assert client.period == 1e-3 and client.model.n == 7


def test_kst_names_are_aliases(client):
    for name in ("net_establishConnection", "net_turnOffServer", "net_pingIIWA", "net_updateDelay",
                 "realTime_startDirectServoJoints", "realTime_stopDirectServoJoints", "realTime_startImpedanceJoints",
                 "realTime_stopImpedanceJoints", "realTime_startDirectServoCartesian", "realTime_startVelControlJoints",
                 "realTime_moveOnPathInJointSpace", "sendJointsPositions", "sendJointsPositionsExTorque",
                 "sendJointsPositionsMTorque", "sendJointsPositionsGetActualJpos", "sendEEfPosition",
                 "sendEEfPositionExTorque", "sendEEfPositionMTorque", "sendJointsVelocities",
                 "sendJointsVelocitiesExTorques", "sendJointsVelocitiesMTorques", "sendJointsVelocitiesGetActualJpos",
                 "sendJointsVelocitiesGetActualEEfPos", "movePTPJointSpace", "movePTPLineEEF", "movePTPHomeJointSpace",
                 "movePTPTransportPositionJointSpace", "movePTPLineEefRelBase", "movePTPLineEefRelEef",
                 "movePTPCirc1OrientationInterpolation", "movePTPArc_AC", "movePTPArcXY_AC", "movePTPArcXZ_AC",
                 "movePTPArcYZ_AC", "movePTPEllipseXY", "movePTPEllipseXZ", "movePTPEllipseYZ",
                 "nonBlocking_isGoalReached", "nonBlocking_movePTPArcXY_AC", "nonBlocking_movePTPArcXZ_AC",
                 "nonBlocking_movePTPArcYZ_AC", "nonBlocking_movePTPArc_AC",
                 "nonBlocking_movePTPCirc1OrientationInterpolation", "nonBlocking_movePTPHomeJointSpace",
                 "nonBlocking_movePTPJointSpace", "nonBlocking_movePTPLineEEF",
                 "nonBlocking_movePTPTransportPositionJointSpace", "movePTP_ConditionalTorque_ArcXY_AC",
                 "movePTP_ConditionalTorque_ArcXZ_AC", "movePTP_ConditionalTorque_ArcYZ_AC",
                 "movePTP_ConditionalTorque_Circ1OrientationInterpolation", "movePTP_ConditionalTorque_HomeJointSpace",
                 "movePTP_ConditionalTorque_JointSpace", "movePTP_ConditionalTorque_LineEEF",
                 "movePTP_ConditionalTorque_LineEefRelBase", "movePTP_ConditionalTorque_TransportPositionJointSpace",
                 "setBlueOff", "setBlueOn", "setPin1Off", "setPin1On", "setPin2Off", "setPin2On", "setPin11Off",
                 "setPin11On", "setPin12Off", "setPin12On", "getEEF_Force", "getEEF_Moment",
                 "getEEFCartesianOrientation", "getEEFCartesianPosition", "getEEFPos", "getJointsExternalTorques",
                 "getJointsMeasuredTorques", "getJointsPos", "getMeasuredTorqueAtJoint", "getExternalTorqueAtJoint",
                 "getEEFOrientationR", "getEEFOrientationQuat", "getPin3State", "getPin4State", "getPin10State",
                 "getPin13State", "getPin16State", "gen_DirectKinematics", "gen_partialJacobeian",
                 "gen_InverseKinematics", "gen_MassMatrix", "gen_CoriolisMatrix", "gen_CentrifugalMatrix",
                 "gen_GravityVector", "gen_InverseDynamics", "gen_DirectDynamics", "gen_NullSpaceMatrix",
                 "startHandGuiding", "startPreciseHandGuiding", "performEventFunctionAtDoubleHit",
                 "eventFunctionAtDoubleHit", "moveWaitForDTWhenInterrupted",
                 # iiwaPy3 spellings
                 "movePTPCirc1OrintationInter", "getEEFCartizianPosition", "getEEFCartizianOrientation",
                 "sendJointsPositionsGetMTorque", "sendJointsPositionsGetExTorque", "sendJointsPositionsGetActualEEFpos",
                 "sendJointsPositionsGetEEF_Force_rel_EEF", "sendEEfPositionGetExTorque", "sendEEfPositionGetActualJpos",
                 "sendEEfPositionGetActualEEFpos", "sendEEfPositionGetEEF_Force_rel_EEF", "sendEEfPositionGetMTorque",
                 "preciseHandGuiding", "close"):
        assert callable(getattr(client, name)), name
    assert "movePTPJointSpace" in KST_NAMES


def test_networking(client, server):
    assert client.ping() < 0.5
    delays = client.net_updateDelay(20)
    assert delays.shape == (20,) and np.all(delays > 0)
    client.net_turnOffServer()
    assert not client.connected
    client.net_establishConnection()
    np.testing.assert_allclose(client.getJointsPos(), Q, atol=1e-3)
    client.disconnect()  # leave without end: the server waits for the next client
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
    np.testing.assert_allclose(client.getEEFPos()[:3, 3], Ta[:3, 3] + 0.03 * np.array(
        [1 - np.cos(np.pi / 4), -np.sin(np.pi / 4), 0]), atol=1.5e-3)


def test_joint_streaming_with_every_feedback(client):
    client.realTime_startDirectServoJoints()
    q = client.getJointsPos()
    with pytest.raises(KstStateError):
        client.getEEFPos()
    for k in range(150):
        q = q.copy()
        q[6] += 0.0005
        fb = client.sendJointsPositionsGetActualJpos(q)
    assert fb.shape == (7,) and fb[6] > Q[6] + 0.02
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
    T = client.getEEFPos()
    client.realTime_startDirectServoCartesian()
    for k in range(100):
        T = T.copy()
        T[2, 3] -= 0.0001
        pose = client.sendEEfPositionGetActualEEFpos(T)
    assert abs(pose[2, 3] - T[2, 3]) < 3e-3
    assert client.sendEEfPosition(T) is None
    assert client.sendEEfPositionGetActualJpos(T).shape == (7,)
    assert client.sendEEfPositionExTorque(T).shape == (7,)
    assert client.sendEEfPositionMTorque(T).shape == (7,)
    assert client.sendEEfPositionGetEEF_Force_rel_EEF(T).shape == (3,)
    client.realTime_stopDirectServoCartesian()


def test_velocity_streaming_with_every_feedback(client):
    client.realTime_startVelControlJoints()
    v = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
    q0 = client.sendJointsVelocitiesGetActualJpos(v)
    time.sleep(0.15)
    q1 = client.sendJointsVelocitiesGetActualJpos(v)
    assert 0.01 < q1[6] - q0[6] < 0.1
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


def test_path_streaming(client):
    path = Q + np.outer(np.linspace(0, 0.05, 50), np.ones(7))
    client.realTime_moveOnPathInJointSpace(path, 0.004)
    assert client.mode == "idle"
    assert client.getJointsPos()[0] > Q[0] + 0.02


def test_robot_protocol_control_loop(client):
    q = client.joint_positions()
    for k in range(200):
        q = q.copy()
        q[0] += 0.0004
        client.command_joint_positions(q)
        client.step()
    assert client.mode == "servo_joints"
    assert client.latest_joint_positions()[0] > Q[0] + 0.03
    assert client.joint_velocities()[0] > 0.05
    assert client.measured_torques().shape == (7,)
    wrench = client.flange_wrench()
    assert wrench.shape == (6,) and np.isfinite(wrench).all()
    assert client.time() > 0.1
    client.command_joint_velocities(np.zeros(7))
    assert client.mode == "velocity"
    client.step()
    client.stop_servo()
    time.sleep(0.15)
    with pytest.raises(StaleFeedbackError):
        client.latest_joint_positions()
    with pytest.raises(JointLimitError):
        client.command_joint_velocities([0, 0, 0, 0, 0, 0, 9.0])


def test_general_purpose_uses_safecobot_models(client):
    m = client.model
    q, qd = Q + 0.1, np.full(7, 0.2)
    T, J = client.gen_DirectKinematics(q)
    np.testing.assert_allclose(T, sc.kinematics.tcp_pose(m, q))
    np.testing.assert_allclose(J, sc.kinematics.jacobian(m, q))
    np.testing.assert_allclose(client.gen_partialJacobeian(q, 4, [0, 0, 0.1]),
                               sc.kinematics.jacobian(m, q, link=4, point=[0, 0, 0.1]))
    r = client.gen_InverseKinematics(Q, T)
    assert r.success
    M = client.gen_MassMatrix(q)
    np.testing.assert_allclose(M, sc.dynamics.mass_matrix(m, q))
    C = client.gen_CoriolisMatrix(q, qd)
    Cc = client.gen_CentrifugalMatrix(q)
    G = sc.dynamics.christoffel(m, q)
    np.testing.assert_allclose(Cc @ qd ** 2, np.einsum("kii,i->k", G, qd ** 2), atol=1e-12)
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
    offsets from the moment the robot starts moving."""

    def __init__(self) -> None:
        self.pulses: list[tuple[float, float, np.ndarray]] = []
        self.on_motion = False
        self.t_motion: float | None = None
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


def test_line_waits_for_a_double_hit_after_contact():
    taps = _Taps()
    twin = make_twin(hooks=(taps,))
    with KstServer(twin, port=0) as srv, KstClient(*srv.address, model=twin.model, ack_delay=0.0) as c:
        T = c.getEEFPos()
        T[0, 3] += 0.04
        push = np.array([0.0, 0.0, -60.0])
        taps.on_motion = True  # a contact 0.2 s into the motion, two taps after it is released
        taps.pulses = [(0.2, 0.35, push), (0.8, 0.88, push * 0.5), (1.15, 1.23, push * 0.5)]
        done = c.moveWaitForDTWhenInterrupted(T, 0.03, torque_limit=8.0, timeout=5.0)
        assert done is True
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
    time.sleep(0.3)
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


class _SlowPeer:
    """A peer that answers every line with a joint vector after ``delay`` seconds (a laggy controller)."""

    def __init__(self, delay: float) -> None:
        self.delay = delay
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
                time.sleep(self.delay)
                try:
                    conn.sendall(("_".join(f"{self.count}.0" for _ in range(7)) + "_\n").encode())
                except OSError:
                    return


def test_timeout_raises_a_typed_error_then_the_next_request_resynchronises():
    peer = _SlowPeer(0.25)
    c = KstClient(*peer.address, timeout=0.1, ack_delay=0.0)
    with pytest.raises(DeviceTimeoutError):
        c.getJointsPos()  # reply 1 comes late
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
        time.sleep(0.3)
        R = c.getEEFPos()[:3, :3]
        f = c.getEEF_Force()
        np.testing.assert_allclose(f, R.T @ push, atol=1.0)
        tau = c.getJointsExternalTorques()
        assert np.abs(tau).max() > 1.0
        w = c.flange_wrench()  # what the flange exerts on the tool: minus the external wrench
        np.testing.assert_allclose(w[:3], -(R.T @ push), atol=1.0)
