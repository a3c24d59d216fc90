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
