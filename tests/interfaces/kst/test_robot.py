"""KstClient's Robot protocol against the simulated server: a 1 kHz command/step loop, its velocity estimate,
the flange wrench, velocity mode and stale feedback."""

from __future__ import annotations

import time

import numpy as np
import pytest

from safecobot import robots
from safecobot.errors import JointLimitError, StaleFeedbackError

pytestmark = pytest.mark.sockets

Q = robots.HOME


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
    for _k in range(200):  # a ramp of joint 1 at 0.4 rad/s, the other joints held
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


# ---------------------------------------------------------------------- rate, stop sequence, stream timeout
def _step_times(robot, n: int, compute: float) -> list[float]:
    """Time spent inside each of ``n`` steps of a loop that computes ``compute`` s per cycle."""
    inside = []
    for _ in range(n):
        time.sleep(compute)
        t = time.perf_counter()
        robot.step()
        inside.append(time.perf_counter() - t)
    return inside


def test_a_loop_slower_than_the_period_steps_back_to_back_without_sleeping(client):
    client.command_joint_velocities(np.zeros(7))
    client.step()
    inside = _step_times(client, 30, compute=0.004)  # 4 ms of "perception" per cycle, period 1 ms
    round_trips = []
    for _ in range(30):
        time.sleep(0.004)
        t = time.perf_counter()
        client.send_joint_velocities(np.zeros(7), feedback="joints")  # the same round trip, no pacing
        round_trips.append(time.perf_counter() - t)
    # each step costs its round trip only: no sleep to the period, no pause to restart a slipped schedule
    assert np.median(inside) < np.median(round_trips) + 0.3e-3, (np.median(inside), np.median(round_trips))
    assert client.late_steps >= 25
    # the longest recent exchange, what the cell loop puts into T_r as the robot's reaction
    assert 0.5 * min(round_trips) < client.round_trip < client.stream_timeout
    client.stop_servo()


def test_a_loop_faster_than_the_period_is_paced_to_it(server, twin):
    from safecobot.interfaces.kst import KstClient

    with KstClient(*server.address, model=twin.model, period=0.005, ack_delay=0.0) as robot:
        robot.command_joint_velocities(np.zeros(7))
        robot.step()
        t = time.perf_counter()
        _step_times(robot, 20, compute=0.0)
        elapsed = time.perf_counter() - t
        assert elapsed >= 20 * 0.005 - 1e-3  # never faster than the period
        assert elapsed < 20 * 0.005 + 0.1  # and sleeps only what is left of it (bound for a loaded machine)
        assert robot.joint_positions() is not None and robot._cycle == pytest.approx(0.005, rel=0.5)


def test_halt_in_velocity_mode_stops_the_arm_and_leaves_the_servo(client, server):
    from kst_helpers import executed_velocity, settle

    from safecobot.interfaces.kst import Mode

    qd = np.zeros(7)
    qd[0] = 0.2
    client.command_joint_velocities(qd)
    for _ in range(50):
        client.step()
    assert abs(executed_velocity(server.controller, 0.02)[0] - 0.2) < 0.05  # it moves
    assert client.halt() is True
    assert client.mode == "idle" and server.controller.mode is Mode.IDLE
    held = server.controller._cmd.copy()  # the controller's joint target no longer moves
    settle(lambda: np.abs(executed_velocity(server.controller, 0.05)).max(), lambda v: v < 1e-3)  # the arm settles
    np.testing.assert_array_equal(server.controller._cmd, held)
    assert client.halt() is True  # nothing streaming: nothing to do
    client.close()
    assert client.halt() is False  # no connection to tell anything to


def test_halt_in_joint_servo_holds_the_measured_position(client, server):
    from kst_helpers import executed_velocity, settle

    q = client.joint_positions()
    for k in range(40):
        target = q.copy()
        target[1] += 0.0003 * (k + 1)
        client.command_joint_positions(target)
        client.step()
    assert client.halt() is True and client.mode == "idle"
    held = server.controller._cmd.copy()
    settle(lambda: np.abs(executed_velocity(server.controller, 0.05)).max(), lambda v: v < 1e-3)
    np.testing.assert_array_equal(server.controller._cmd, held)
    np.testing.assert_allclose(held, client.joint_positions(), atol=2e-3)  # held where it was measured


def test_a_robot_that_stops_answering_is_noticed_within_the_stream_timeout():
    from kst_helpers import ScriptedPeer

    from safecobot.errors import ConfigurationError, DeviceTimeoutError
    from safecobot.interfaces.kst import KstClient

    with pytest.raises(ConfigurationError, match="stream_timeout must be a finite number > 0"):
        KstClient("127.0.0.1", 1, stream_timeout=0.0, connect=False)
    peer = ScriptedPeer()
    robot = KstClient(*peer.address, timeout=2.0, stream_timeout=0.1, ack_delay=0.0)
    try:
        robot.command_joint_velocities(np.full(7, 0.01))
        robot.step()
        peer.frozen.set()  # the controller hangs: no reply any more
        t = time.monotonic()
        with pytest.raises(DeviceTimeoutError, match=r"within 0\.1 s"):
            robot.step()
        assert time.monotonic() - t < 1.0  # the stream timeout, not the 2 s request timeout
        t = time.monotonic()
        with pytest.raises(DeviceTimeoutError, match="resynchronisation failed"):
            robot.step()  # the next cycle resynchronises within the stream timeout too, not within seconds
        assert time.monotonic() - t < 1.0
        t = time.monotonic()
        assert robot.halt() is False  # the zero velocity went out; nothing confirms it
        assert time.monotonic() - t < 1.0  # it does not wait for a resynchronisation
        sent = peer.take()
        zero = sent.index("velJDC_0.0_0.0_0.0_0.0_0.0_0.0_0.0_")  # the zero velocity, then the stop
        assert sent[zero + 1 :] == ["stopDirectServoJoints"] and robot.mode == "idle"
    finally:
        robot.disconnect()
        peer.close()
