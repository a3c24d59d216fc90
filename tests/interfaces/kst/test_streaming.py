"""KstClient's servo modes against the simulated server: DirectServo joints and Cartesian, velocity and
impedance streaming with every feedback variant, path streaming, and a 1 kHz soak without lost replies."""

from __future__ import annotations

import time

import numpy as np
import pytest
from kst_helpers import executed_velocity, settle

from safecobot import robots
from safecobot.errors import (
    ConfigurationError,
    DeviceTimeoutError,
    InputShapeError,
    InputValueError,
    JointLimitError,
    KstStateError,
)

pytestmark = pytest.mark.sockets

Q = robots.HOME


def test_joint_streaming_with_every_feedback(client):
    client.realTime_startDirectServoJoints()
    q = client.getJointsPos()
    with pytest.raises(KstStateError):
        client.getEEFPos()
    for _k in range(150):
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
    with pytest.raises(InputValueError, match="feedback must be one of"):
        client.send_joint_positions(q, feedback="torques")
    assert client.measured_torques().shape == (7,)  # through the streaming channel
    with pytest.raises(JointLimitError):
        client.sendJointsPositions(q + np.array([0.3, 0, 0, 0, 0, 0, 0]))  # a jump above the speed limit
    client.realTime_stopDirectServoJoints()
    assert client.mode == "idle"
    assert client.getEEFPos().shape == (4, 4)


def test_cartesian_streaming_with_every_feedback(client):
    T = T0 = client.getEEFPos()
    client.realTime_startDirectServoCartesian()
    for _k in range(100):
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
    with pytest.raises(ConfigurationError, match="tool mass must lie in"):
        client.realTime_startImpedanceJoints(20.0, [0, 0, 0], 900, 80, 50)
    with pytest.raises(ConfigurationError, match="stiffness out of range"):
        client.realTime_startImpedanceJoints(1.0, [0, 0, 0], 9000, 80, 50)
    assert client.mode == "idle"  # nothing was sent


def test_path_streaming(client, server):
    path = Q + np.outer(np.linspace(0, 0.05, 50), np.ones(7))
    client.realTime_moveOnPathInJointSpace(path, 0.004)
    assert client.mode == "idle"
    np.testing.assert_allclose(server.controller.joint_target, path[-1], rtol=0, atol=1e-12)  # the whole path went out
    # the stop leaves the robot where it got to, which depends on how fast the server ran: somewhere along the path
    dq = client.getJointsPos() - Q
    assert dq[0] > 0 and np.all(dq > -1e-3) and np.all(dq < 0.05 + 1e-3), dq
    with pytest.raises(InputShapeError, match=r"path must have shape \(k, 7\)"):
        client.realTime_moveOnPathInJointSpace(path[:, :6], 0.004)
    with pytest.raises(JointLimitError, match="path point 1"):
        client.realTime_moveOnPathInJointSpace([Q, Q + [3.0, 0, 0, 0, 0, 0, 0]], 0.004)
    with pytest.raises(InputValueError, match="time step"):
        client.realTime_moveOnPathInJointSpace(path, 0.0)
    assert client.mode == "idle"  # none of them started the servo mode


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
