"""KstClient's PTP motions against the simulated server (joint, line, circle, arcs, ellipse, torque-conditional,
blocking and non-blocking), and the wait for a motion's end: bounded by its expected duration."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from kst_helpers import ScriptedPeer

from safecobot import robots
from safecobot.errors import DeviceTimeoutError, InputValueError, JointLimitError, KstStateError
from safecobot.interfaces.kst import KstClient, codec
from safecobot.interfaces.kst.motion import plan_joint_ptp
from safecobot.interfaces.kst.motions import MOTION_MARGIN_REL, MOTION_MARGIN_S, motion_margin

pytestmark = pytest.mark.sockets

Q = robots.HOME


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
    with pytest.raises(InputValueError, match=r"relative joint speed must lie in \(0, 1\]"):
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
    with pytest.raises(InputValueError, match="metres, not millimetres"):
        client.movePTPLineEEF(_pose_mm(T0), 0.1)  # mm by mistake
    with pytest.raises(InputValueError, match="m/s, not mm/s"):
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


def test_motion_wait_timeout_then_the_motion_still_ends(client):
    client.nonBlocking_movePTPJointSpace(Q + 0.1, 0.5)
    with pytest.raises(DeviceTimeoutError):
        client.wait_motion(timeout=0.05)
    assert client.motion_pending
    assert client.wait_motion() is True
    np.testing.assert_allclose(client.getJointsPos(), Q + 0.1, atol=np.radians(0.1))  # resynchronised first
    assert client.resyncs == 1


# ---------------------------------------------------------------------- the bounded wait, on a scripted peer
def _expected(peer: ScriptedPeer, target, rel: float) -> float:
    return plan_joint_ptp(robots.iiwa14(), peer.q, target, rel).duration


def test_a_server_that_freezes_mid_motion_is_detected_after_the_expected_duration_plus_the_margin():
    """The peer acknowledges the trigger, then answers nothing (a stopped process): the wait gives up
    after expected + margin + one request timeout, naming the motion, far below motion_timeout; once the
    server answers again, the motion's end is still collected and the stream resynchronises."""
    peer = ScriptedPeer(freeze_on_trigger=True)
    target = peer.q + [0.3, 0, 0, 0, 0, 0, 0]
    expected = _expected(peer, target, 0.5)
    margin = motion_margin(expected)
    assert margin == MOTION_MARGIN_S == 1.0 and 0.3 < expected < 4.0
    c = KstClient(*peer.address, timeout=0.3, ack_delay=0.0)  # motion_timeout: the default 300 s
    try:
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeoutError) as err:
            c.move_joints(target, 0.5)
        elapsed = time.monotonic() - t0
        msg = str(err.value)
        assert msg.startswith("movePTPJointSpace to [") and "did not answer getJointsPositions within 0.3 s" in msg
        m = re.search(r"did not end within ([\d.]+) s \(expected ([\d.]+) s \+ margin ([\d.]+) s\)", msg)
        assert m, msg
        assert float(m.group(2)) == pytest.approx(expected, abs=0.006) and float(m.group(3)) == 1.0
        assert float(m.group(1)) == pytest.approx(expected + margin, abs=0.006)
        assert expected + margin + c.timeout - 0.05 <= elapsed <= expected + margin + c.timeout + 1.0, elapsed
        assert c.motion_pending and c.timeouts == 1
        sent = peer.take()
        assert [line.split("_")[0] for line in sent] == ["getJointsPositions", "jRelVel", "jp", "doPTPinJS"] + [
            "getJointsPositions"
        ]  # the start joints, the motion, then one probe
        with pytest.raises(KstStateError):
            c.set_output("blue", True)  # still pending: its done would be indistinguishable
        peer.frozen.clear()  # the server runs again: the probe's reply, then the motion's end
        peer._send(codec.format_values(peer.q) + "\n")
        peer._send("done\n")
        assert c.wait_motion() is True
        np.testing.assert_array_equal(c.joint_positions(), peer.q)  # resynchronised first
        assert c.resyncs == 1
    finally:
        c.disconnect()
        peer.close()


def test_a_slow_but_answering_server_is_waited_for_with_probes():
    """A robot slower than the model (override, T1, a paused motion): the probes are answered, so the
    wait goes on past expected + margin until the motion's end, and motion_timeout still caps it."""
    target = robots.HOME + [0.3, 0, 0, 0, 0, 0, 0]
    expected = plan_joint_ptp(robots.iiwa14(), robots.HOME, target, 0.5).duration
    late = expected + motion_margin(expected) + 1.3
    peer = ScriptedPeer(motion_s=late)
    c = KstClient(*peer.address, timeout=0.5, ack_delay=0.0)
    try:
        t0 = time.monotonic()
        assert c.movePTPJointSpace(target, 0.5) is True
        elapsed = time.monotonic() - t0
        assert late <= elapsed <= late + 1.0 and c.timeouts == 0
        probes = [line for line in peer.take()[4:] if line == "getJointsPositions"]
        assert len(probes) >= 1
    finally:
        c.close()
        peer.close()
    peer = ScriptedPeer(final=False)  # answers, never ends the motion
    c = KstClient(*peer.address, timeout=0.5, motion_timeout=expected + motion_margin(expected) + 1.5, ack_delay=0.0)
    try:
        with pytest.raises(
            DeviceTimeoutError, match=r"did not end within motion_timeout = .* still answers getJointsPositions"
        ):
            c.movePTPJointSpace(target, 0.5)
    finally:
        c.disconnect()
        peer.close()


def test_motion_timeout_caps_the_wait_for_a_server_that_answers_but_never_ends_the_motion():
    peer = ScriptedPeer(final=False)
    c = KstClient(*peer.address, timeout=0.5, motion_timeout=1.0, ack_delay=0.0)
    try:
        t0 = time.monotonic()
        with pytest.raises(
            DeviceTimeoutError,
            match=r"movePTPLineEEF to \(.*\) m did not end within motion_timeout = 1 s .* which is shorter than",
        ):
            T = peer.tcp.copy()
            T[2, 3] -= 0.01
            c.movePTPLineEEF(T, 0.1)
        assert 1.0 <= time.monotonic() - t0 <= 1.8
    finally:
        c.disconnect()
        peer.close()


def test_a_motion_without_an_expected_duration_is_bounded_by_motion_timeout():
    """The client cannot plan a circle through collinear points (the server would refuse it): no bound
    but ``motion_timeout``."""
    peer = ScriptedPeer(freeze_on_trigger=True)
    c = KstClient(*peer.address, timeout=0.5, motion_timeout=0.8, ack_delay=0.0)
    try:
        via, end = peer.tcp.copy(), peer.tcp.copy()
        via[0, 3] += 0.02
        end[0, 3] += 0.04
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeoutError, match="its duration could not be computed"):
            c.movePTPCirc1OrientationInterpolation(via, end, 0.1)
        assert 0.8 <= time.monotonic() - t0 <= 1.5
    finally:
        c.disconnect()
        peer.close()


def test_the_margin_is_max_one_second_or_a_quarter():
    assert motion_margin(0.0) == 1.0 and motion_margin(4.0) == 1.0 and motion_margin(10.0) == 2.5
    assert MOTION_MARGIN_REL == 0.25
