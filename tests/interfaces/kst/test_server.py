"""KstServer over real loopback sockets: reply semantics of the real server, bad input answered with
nak (never deafness), motions, servo modes, sessions, and the original iiwaPy3 wire behaviour."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest
from kst_helpers import IiwaPy3Socket, Raw, executed_velocity, iiwapy3_joints, settle

from safecobot import robots
from safecobot.errors import ConfigurationError
from safecobot.interfaces.kst import KstServer, codec

pytestmark = pytest.mark.sockets

Q = robots.HOME


def jp(prefix: str, q) -> bytes:
    return ("{}_{}\n".format(prefix, "_".join(f"{v:.5f}" for v in q) + "_")).encode()  # MATLAB's %0.5f


def test_getters_reply_in_java_format(server, twin):
    with Raw(server.address) as r:
        q = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        np.testing.assert_allclose(q, Q, atol=1e-3)
        pose = r.ask(b"Eef_pos\n")
        assert pose.endswith("_") and len(codec.parse_values(pose)) == 6
        assert len(codec.parse_values(r.ask(b"Eef_force\n"))) == 3
        assert len(codec.parse_values(r.ask(b"Eef_moment\n"))) == 3
        assert len(codec.parse_values(r.ask(b"Torques_ext_J\n"))) == 7
        tau = codec.parse_values(r.ask(b"Torques_m_J\n"), 7)
        assert abs(tau[1]) > 1.0  # gravity on joint 2
        r.send(b"getPin10\n")
        assert r.line() == "1" and r.line() == ""  # "1\n\n"
        assert r.ask(b"blueOn\n") == "done"
        assert r.ask(b"pin11on\n") == "done"
        assert twin.digital_outputs[2]
        assert r.ask(b"pin11off\n") == "done"
        assert not twin.digital_outputs[2]
        assert "E" in codec.java_double(1.2345e-4)


@pytest.mark.parametrize(
    "bad",
    [
        b"hello\n",
        b"jp_0.1_0_0_0_0_0\n",
        b"jp_0.1_0_0_x_0_0_0_\n",
        b"jp_0_0_0_nan_0_0_0_\n",
        b"cArtixanPosition_1_2_3_4_5_abc_\n",
        b"DcSeCarJP_1,5_0_0_0_0_0_\n",
        b"jf_0_0_0_0_0_0_NaN_\n",
        b"velJDC_9_0_0_0_0_0_0_\n",
        b"jp_3.5_0_0_0_0_0_0_\n",
        b"\x00\xff\xfe\n",
        b"TFtrans_1_2_3_4_5\n",
        b"jRelVel_-1_\n",
        b"startSmartImpedneceJoints_20_0_0_0_900_80_50_\n",
        b"preciseHandGuiding1_1.5_0_0_0.1\n",
        b"Eef_posX\n",
    ],
)
def test_bad_input_is_answered_nak_and_the_server_keeps_serving(server, bad):
    with Raw(server.address) as r:
        assert r.ask(bad) == "nak"
        assert len(codec.parse_values(r.ask(b"getJointsPositions\n"), 7)) == 7
        assert r.ask(b"Eef_pos\n").count("_") == 6
    assert server.naks >= 1


def test_empty_lines_get_no_reply(server):
    with Raw(server.address) as r:
        r.send(b"\n\r\n\r\n  \n")
        assert r.silent()
        assert r.ask(b"blueOff\n") == "done"


def test_fast_commands_get_no_reply(server):
    with Raw(server.address) as r:
        r.send(jp("jf", Q))
        r.send(b"DcSeCar_500_0_600_3.14_0_3.14_\n")
        assert r.silent()


def test_interleaved_commands_in_one_write_are_answered_in_order(server):
    with Raw(server.address) as r:
        r.send(b"getJointsPositions\nblueOn\ngetPin3\nhello\n" + jp("jpMT", Q) + b"Eef_force\n")
        assert len(codec.parse_values(r.line(), 7)) == 7
        assert r.line() == "done"
        assert r.line() == "1" and r.line() == ""
        assert r.line() == "nak"
        assert len(codec.parse_values(r.line(), 7)) == 7
        assert len(codec.parse_values(r.line(), 3)) == 3


def test_truncated_line_is_answered_when_complete(server):
    with Raw(server.address) as r:
        r.send(b"getJoints")
        assert r.silent(0.1)
        r.send(b"Positions\r\n")
        assert len(codec.parse_values(r.line(), 7)) == 7


def test_oversized_line_gets_one_nak(server):
    with Raw(server.address) as r:
        r.send(b"A" * 20000)
        assert r.line() == "nak"
        r.send(b"B" * 5000 + b"\n")
        assert r.ask(b"getJointsPositions\n").count("_") == 7


def test_truncated_input_then_drop_then_next_client(server):
    r = Raw(server.address)
    r.send(b"jp_0.1_0_0")
    r.close()
    settle(lambda: server.connected, lambda connected: not connected)  # the server noticed the drop
    with Raw(server.address) as r2:
        assert r2.ask(b"getJointsPositions\n").count("_") == 7


def test_ptp_sends_two_dones_and_answers_fast_commands_during_it(server):
    with Raw(server.address) as r:
        assert r.ask(b"jRelVel_0.5_\n") == "done"
        target = Q + np.array([0.3, 0, 0, 0, 0, 0, 0])
        assert r.ask(jp("jp", target)) == "done"
        t0 = time.monotonic()
        assert r.ask(b"doPTPinJS\n") == "done"
        seen = []  # answered during the motion: poll until it shows (it may start late on a loaded machine)
        settle(
            lambda: seen.append(codec.parse_values(r.ask(b"getJointsPositions\n"), 7)[0]) or seen[-1],
            lambda q0: q0 > Q[0] + 0.05,
        )
        r.send(b"Eef_pos\n")  # main thread: answered after the motion
        assert r.line(30.0) == "done"
        elapsed = time.monotonic() - t0
        assert r.line().count("_") == 6
        assert elapsed > 0.3  # a real jerk-limited profile (0.96 s of controller time), not an instant reply
        assert all(np.diff(seen) >= -1e-3) and seen[-1] < target[0] + 1e-3  # towards the target, not past it
        q = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        np.testing.assert_allclose(q, target, atol=np.radians(0.1))


def test_zero_length_ptp_dones_never_coalesce(server):
    with Raw(server.address) as r:
        r.ask(b"jRelVel_0.5_\n")
        q = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        r.ask(codec.encode_joint_target(q))
        gap = server.min_reply_gap
        for _attempt in range(10):
            t0 = time.monotonic()  # before the request, so before the server's first done
            r.send(b"doPTPinJS\n")
            data = r.sock.recv(1024)
            if data == b"done\n":
                data = r.sock.recv(1024)
                assert data == b"done\n" and time.monotonic() - t0 >= gap  # the server kept the gap
                break
            # both in one recv: a correct server only lets that happen when this reader was late by the gap
            # (a stalled thread on a loaded machine): inconclusive, try again
            assert data == b"done\ndone\n" and time.monotonic() - t0 >= gap, data
        else:
            pytest.fail("this reader was late every time: the gap could not be observed")


def test_unreachable_line_is_acknowledged_then_refused(server):
    with Raw(server.address) as r:
        r.ask(b"jRelVel_100_\n")
        r.ask(b"cArtixanPosition_3000_0_600_3.14_0_3.14_\n")
        assert r.ask(b"doPTPinCS\n") == "done"
        assert r.line(30.0) == "nak"
        assert r.ask(b"getJointsPositions\n").count("_") == 7


def test_torque_conditional_ptp(server):
    with Raw(server.address) as r:
        r.ask(b"jRelVel_0.5_\n")
        r.ask(jp("jp", Q + 0.2))
        assert r.ask(b"doPTP!inJS\n") == "done"  # no triple: no motion, an immediate done
        assert r.line() == "done"
        q0 = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        assert r.ask(b"doPTP!inJS_1_-200_-100_\n") == "done"  # joint 2 never in [-200, -100] N m: stops at once
        assert r.line(30.0) == "interrupted"
        q1 = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        assert np.abs(q1 - q0).max() < 0.05
        assert r.ask(b"doPTP!inJS_0_-500_500_\n") == "done"
        assert r.line(30.0) == "done"
        assert r.ask(b"doPTP!inJS_0_-1\n") == "done"  # not a triple: acknowledged, then refused
        assert r.line() == "nak"


def test_servo_mode_defers_main_thread_commands_until_stop(server):
    with Raw(server.address) as r:
        assert r.ask(b"startDirectServoJoints\n") == "done"
        target = Q + np.array([0, 0, 0, 0, 0, 0, 0.05])
        for _ in range(200):
            fb = codec.parse_values(r.ask(jp("jpJP", target)), 7)
        fb = settle(
            lambda: codec.parse_values(r.ask(jp("jpJP", target)), 7),  # the server may lag: wait for it
            lambda fb: np.abs(fb - target).max() < 2e-4,
        )
        np.testing.assert_allclose(fb, target, atol=2e-4)
        r.send(b"Eef_pos\n")
        assert r.silent(0.1)  # the main thread is in the servo loop
        assert len(codec.parse_values(r.ask(jp("jpEEfP", target)), 6)) == 6
        assert len(codec.parse_values(r.ask(jp("jpEEfFrelEEF", target)), 3)) == 3
        assert len(codec.parse_values(r.ask(jp("jpExT", target)), 7)) == 7
        assert r.ask(b"stopDirectServoJoints\n") == "done"
        assert r.line().count("_") == 6  # the deferred Eef_pos


def test_servo_target_outside_the_limits_is_refused(server):
    with Raw(server.address) as r:
        r.ask(b"startDirectServoJoints\n")
        assert r.ask(jp("jpJP", [3.0, 0, 0, 0, 0, 0, 0])) == "nak"
        q = codec.parse_values(r.ask(b"getJointsPositions\n"), 7)
        np.testing.assert_allclose(q, Q, atol=1e-3)
        assert r.ask(b"stopDirectServoJoints\n") == "done"


def test_cartesian_servo_and_velocity_modes(server):
    with Raw(server.address) as r:
        T0 = codec.parse_pose_reply(r.ask(b"Eef_pos\n"))
        assert r.ask(b"stDcEEf_\n") == "done"
        T = T0.copy()
        T[2, 3] -= 0.01
        line = codec.encode_cartesian_target(T, "pose")
        for _ in range(300):
            pose = codec.parse_pose_reply(r.ask(line))
        pose = settle(lambda: codec.parse_pose_reply(r.ask(line)), lambda p: np.abs(p[:3, 3] - T[:3, 3]).max() < 1e-4)
        np.testing.assert_allclose(pose[:3, 3], T0[:3, 3] + (0, 0, -0.01), atol=1e-4)  # 1 cm down (10 mm on the wire)
        assert r.ask(b"DcSeCarW_" + line.split(b"_", 1)[1]) == "done"  # unhandled on the real server
        assert r.ask(b"stopDirectServoJoints\n") == "done"
        assert r.ask(b"stVelDcJoint_\n") == "done"
        qd = np.array([0.2, 0, 0, 0, 0, 0, 0])
        v = codec.encode_joint_velocities(qd, "joints")
        q0 = codec.parse_values(r.ask(v), 7)
        np.testing.assert_array_equal(server.controller.joint_velocity, qd)
        # well past the start-up transient of the servo
        q1 = settle(lambda: codec.parse_values(r.ask(v), 7), lambda q: q[0] - q0[0] > 0.04)
        np.testing.assert_allclose(q1[1:], q0[1:], atol=1e-3)  # joint 1 turns forward, the others hold
        # the rate in the controller's own time (how much wall time it takes depends on the machine's load)
        np.testing.assert_allclose(executed_velocity(server.controller), qd, atol=2e-3)
        assert r.ask(codec.encode_joint_velocities(np.zeros(7))) == "done"
        assert r.ask(b"stopDirectServoJoints\n") == "done"


@pytest.mark.parametrize("spelling, dones", [("startSmartImpedneceJoints", 2), ("startSmartImpedanceJoints", 1)])
def test_impedance_stop_replies_follow_the_start_spelling(server, spelling, dones):
    with Raw(server.address) as r:
        assert r.ask(f"{spelling}_1.0_0.0_0.0_0.0_900_80_50_\n".encode()) == "done"
        assert r.ask(jp("jp", Q + 0.01)) == "done"
        assert r.ask(b"stopDirectServoJoints\n") == "done"
        if dones == 2:
            assert r.line() == "done"
        assert r.silent(0.1)


def test_impedance_stop_mode_option(twin):
    with KstServer(twin, port=0, impedance_stop="lenient") as srv, Raw(srv.address) as r:
        r.ask(b"startSmartImpedneceJoints_1.0_0.0_0.0_0.0_900_80_50_\n")
        assert r.ask(b"stopDirectServoJoints\n") == "done"
        assert r.silent(0.1)
    with pytest.raises(ConfigurationError, match="impedance_stop must be"):
        KstServer(twin, port=0, impedance_stop="sometimes")
    with pytest.raises(ConfigurationError, match="port must be an int"):
        KstServer(twin, port=70000)


def test_end_closes_without_reply_and_a_new_client_is_served(server):
    r = Raw(server.address)
    r.send(b"end\n")
    with pytest.raises(ConnectionError):
        r.line(30.0)  # generous: the server closes it, whenever it gets to it
    r.close()
    with Raw(server.address) as r2:
        assert r2.ask(b"getJointsPositions\n").count("_") == 7
    assert server.sessions == 2


def test_a_second_client_is_refused_while_one_is_connected(server):
    with Raw(server.address) as r:
        assert r.ask(b"blueOn\n") == "done"
        s2 = socket.create_connection(server.address, timeout=2.0)
        try:
            s2.sendall(b"getJointsPositions\n")
            assert s2.recv(100) == b""  # closed by the server
        except ConnectionResetError:
            pass  # closed by the server before our request arrived
        s2.close()
        assert r.ask(b"blueOff\n") == "done"


def test_client_drop_during_servo_ends_the_mode(server):
    r = Raw(server.address)
    r.ask(b"startDirectServoJoints\n")
    r.close()
    settle(lambda: server.controller.mode.value, lambda mode: mode == "idle")
    with Raw(server.address) as r2:
        r2.ask(b"jRelVel_1.0_\n")
        r2.ask(codec.encode_joint_target(Q + 0.02))
        assert r2.ask(b"doPTPinJS\n") == "done"
        assert r2.line(30.0) == "done"


def test_tool_transform(server):
    with Raw(server.address) as r:
        p0 = codec.parse_pose_reply(r.ask(b"Eef_pos\n"))
        assert r.ask(b"TFtrans_0_0_100_0_0_0\n") == "done"
        p1 = codec.parse_pose_reply(r.ask(b"Eef_pos\n"))
        np.testing.assert_allclose(p1[:3, 3], p0[:3, 3] + p0[:3, 2] * 0.1, atol=1e-6)
        assert r.ask(b"TFtrans_1_2_3\n") == "nak"  # the real server terminates here
        assert r.ask(b"handGuiding\n") == "done"
        assert r.ask(b"preciseHandGuiding2_-1.5_0.0_0.0_0.1\n") == "done"


def test_original_iiwapy3_wire_behaviour_works_unchanged(server):
    """iiwaPy3 as it goes on the wire: one recv per reply, double line ends, its number formats,
    its impedance spelling, a PTP after an impedance stop (which desyncs it on a faithful server)."""
    s = IiwaPy3Socket(server.address)
    assert len(s.getters_send("getJointsPositions", 7)) == 7
    assert len(s.getters_send("Eef_pos", 6)) == 6
    assert s.ptp_send("TFtrans_50_25_0_0_0_0.5") == "done\n"
    assert s.ptp_send("blueOn") == "done\n"
    s.send("getPin3\n")
    assert s.receive() == "1\n\n"
    # movePTPJointSpace
    assert s.ptp_send("jRelVel_0.5_") == "done\n"
    target = Q + 0.05
    assert s.senders_send(f"jp_{iiwapy3_joints(target)}\n") == "done\n"
    assert s.ptp_send("doPTPinJS") == "done\n"
    assert s.receive() == "done\n"  # awaitConfirmation: the second done, alone in its recv
    # movePTPLineEefRelBase
    assert s.ptp_send("jRelVel_50_") == "done\n"
    assert s.senders_send("cArtixanPosition_0.0_0.0_10.0_0_0_0_\n") == "done\n"
    assert s.ptp_send("doPTPinCSRelBase") == "done\n"
    assert s.receive() == "done\n"
    # realTime impedance with iiwaPy3's spelling, stream, stop (one recv), then a PTP that must not shift
    s.real_time_send("startSmartImpedanceJoints_1.0_0.0_0.0_0.0_900_80_50_")
    for _ in range(5):
        assert s.senders_send(f"jp_{iiwapy3_joints(target)}\n") == "done\n"
    assert s.real_time_send("stopDirectServoJoints") == "done\n"
    # DirectServo with every feedback variant iiwaPy3 uses
    assert s.real_time_send("startDirectServoJoints") == "done\n"
    for prefix, n in (("jpMT", 7), ("jpExT", 7), ("jpJP", 7), ("jpEEfP", 6)):
        reply = s.senders_send(f"{prefix}_{iiwapy3_joints(target)}\n")
        assert reply.endswith("_\n") and reply.count("_") == n
    assert s.real_time_send("stopDirectServoJoints") == "done\n"
    assert s.ptp_send("jRelVel_0.5_") == "done\n"
    assert s.senders_send(f"jp_{iiwapy3_joints(Q)}\n") == "done\n"
    assert s.ptp_send("doPTPinJS") == "done\n"
    assert s.receive() == "done\n"
    s.close()


def test_matlab_style_non_blocking_polling(server):
    """MATLAB's nonBlockingCheck_WithFeedback: poll with DcSeCarJP_ dummies during a PTP; a reply without
    '_' is the motion's end, and the next line is the poll's real feedback."""
    with Raw(server.address) as r:
        assert r.ask(b"jRelVel_1.0_\n") == "done"
        assert r.ask(jp("jp", Q + np.array([0.15, 0, 0, 0, 0, 0, 0]))) == "done"
        assert r.ask(b"doPTPinJS\n") == "done"
        polls, finished = 0, False
        dummy = b"DcSeCarJP_0.00000_0.00000_0.00000_0.00000_0.00000_0.00000_\n"
        while not finished and polls < 2000:
            reply = r.ask(dummy, 30.0)
            polls += 1
            if "_" not in reply:
                assert reply == "done"
                assert len(codec.parse_values(r.line(), 7)) == 7  # the poll's own reply follows
                finished = True
            else:
                assert len(codec.parse_values(reply, 7)) == 7
            time.sleep(0.01)
        assert finished and polls > 5
        # MATLAB's torque-conditional reader loops on fgets until "done" or "interrupted"
        r.ask(jp("jp", Q))
        r.send(b"doPTP!inJS_1_-300_300_3_-176_176_\n")
        lines = [r.line()]
        while lines[-1] not in ("done", "interrupted") or len(lines) < 2:
            lines.append(r.line(30.0))
        assert lines == ["done", "done"]
