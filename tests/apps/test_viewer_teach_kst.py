"""Teach mode on a real robot (``safecobot view teach --kst HOST[:PORT]``), against the simulated KST server.

The server runs in-process on a free loopback port, backed by the twin teach mode's own robot (same
model, 1.2 kg tool, industrial servo) with its virtual hand: here the hand plays the operator pushing
the *real* handle, on the server's side of the wire. The page is opened by :func:`open_viewer` with
``kst=...``, the code path of the CLI; everything the robot does goes through the KST client.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading

import numpy as np
import pytest

from safecobot import kinematics
from safecobot.apps.viewer.server import KST_DEFAULT_PORT, open_viewer, parse_kst_address
from safecobot.apps.viewer.teach import PLAY, TEACH, kst_teach_session, twin_teach_session
from safecobot.apps.viewer.teach_page import NO_JOG_NOTE, program_markdown
from safecobot.errors import ConfigurationError, DeviceConnectionError
from safecobot.interfaces.kst import KstClient, KstServer
from safecobot.interfaces.kst.controller import Mode
from waiting import settle

pytestmark = pytest.mark.sockets  # the simulated KST server and the page's robot thread

#: Bound on every wait: no timing requirement, only "never gets there" turned into a failure.
WAIT = 120.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(read, reached):
    """Poll ``read()`` until ``reached(value)``; fail (not hang) after the generous ``WAIT`` [s]."""
    return settle(read, reached, timeout=WAIT, pause=0.01)


def _run(page, fn):
    """Run ``fn`` on the page's robot thread (the only one that talks to the robot) and return its result."""
    done, out = threading.Event(), {}

    def wrapped():
        try:
            out["value"] = fn()
        finally:
            done.set()

    page.submit(wrapped)
    assert done.wait(WAIT), "the robot thread did not run the command"
    return out.get("value")


@pytest.fixture(scope="module")
def cell():
    """The simulated KST server on the twin teach mode's robot; the virtual hand is the operator's."""
    twin_session = twin_teach_session()
    # one jog on the twin first: it compiles the Numba kernels of both sides (the server's twin and
    # the client's hand-guiding controller), which would otherwise stall the first KST requests
    twin_session.jog("+x")
    twin_session.run_until_rest()
    with KstServer(twin_session.robot, port=0) as srv:
        yield srv, twin_session.robot, twin_session.hand
    # the server stopped: nothing of it is left running


def _server_q(srv) -> np.ndarray:
    """Joint positions of the server's robot [rad], read on the server side (not through the client)."""
    return srv.controller.snapshot().q.copy()


def _tcp(srv) -> np.ndarray:
    """TCP position of the server's robot [m] (base frame), from its joints on the server side."""
    return kinematics.tcp_pose(srv.controller.robot.model, _server_q(srv))[:3, 3]


def _push(srv, hand, force, distance: float = 3e-3) -> None:
    """The operator pushes the handle of the server's robot with ``force`` (3,) [N] (base frame)
    until it has moved ``distance`` [m] along the push, then lets go (as a person does: a push
    does not end by the clock, which would make the test depend on how fast the client's first
    cycles run while Numba compiles)."""
    f = np.asarray(force, dtype=float)
    p0 = _tcp(srv)
    hand.push(f, WAIT, srv.controller.snapshot().time)
    _wait_for(lambda: float((_tcp(srv) - p0) @ f) / np.linalg.norm(f), lambda moved: moved >= distance)
    hand.release()


def _wait_rest(page, srv, hand) -> None:
    """Wait until the push is over and the page's session (through the client) sees the robot at rest."""
    _wait_for(lambda: hand.pushing(srv.controller.snapshot().time), lambda pushing: not pushing)
    _wait_for(lambda: _run(page, lambda: page.session.at_rest), bool)


def test_parse_kst_address():
    assert parse_kst_address("172.31.1.147") == ("172.31.1.147", KST_DEFAULT_PORT) == ("172.31.1.147", 30001)
    assert parse_kst_address("127.0.0.1:30002") == ("127.0.0.1", 30002)
    assert parse_kst_address("robot.local:1") == ("robot.local", 1)
    assert parse_kst_address("[::1]:30003") == ("::1", 30003)
    assert parse_kst_address("::1") == ("::1", 30001)
    for bad in ("", "127.0.0.1:", "127.0.0.1:x", "127.0.0.1:0", "127.0.0.1:70000", ":30001", "[::1", "[::1]30001"):
        with pytest.raises(ConfigurationError, match="--kst"):
            parse_kst_address(bad)


def test_teach_save_gripper_program_and_play_through_kst(cell, tmp_path):
    srv, twin, hand = cell
    sessions0 = srv.sessions
    h = open_viewer("teach", port=_free_port(), kst=f"127.0.0.1:{srv.address[1]}", out=str(tmp_path))
    page = h.page
    try:
        client = page.session.robot
        assert h.mode == "teach, real robot" and isinstance(client, KstClient)
        assert client.mode == "servo_joints" and srv.controller.mode is Mode.SERVO_JOINTS  # DirectServo joints
        assert srv.sessions == sessions0 + 1 and page.session.hand is None
        # the client's TCP is the teach tool's handle, as on the twin
        np.testing.assert_allclose(client.model.tool, twin.model.tool, atol=1e-12)

        # jog: disabled on the page, and refused with the reason if sent anyway
        assert all(b.disabled for b in page.jog_buttons.values()) and page.jog_note.content == NO_JOG_NOTE
        assert "push the handle" in program_markdown(page.session)
        _run(page, lambda: page.session.jog("+x"))
        assert "on a real robot push the handle" in page.error
        status = _wait_for(lambda: page.status.content, lambda text: "on a real robot push the handle" in text)
        assert "through KST 127.0.0.1:" in status  # the page's status text, as the robot thread redraws it

        # the operator pushes the handle along +y: the precision hand-guiding controller follows
        p0 = kinematics.tcp_pose(twin.model, _server_q(srv))[:3, 3]
        _push(srv, hand, (0.0, 20.0, 0.0))
        _wait_rest(page, srv, hand)
        p1 = kinematics.tcp_pose(twin.model, _server_q(srv))[:3, 3]
        assert p1[1] - p0[1] > 2e-3  # it moved along the push
        assert np.abs(np.delete(p1 - p0, 1)).max() < 0.1 * (p1[1] - p0[1])  # and mostly along it only

        # save pose: the server robot's joints and its exact TCP pose
        step = _run(page, page.session.save_pose)
        np.testing.assert_allclose(step.q, _server_q(srv), atol=1e-6)
        np.testing.assert_allclose(step.pose(), kinematics.tcp_pose(twin.model, _server_q(srv)), atol=1e-6)

        # gripper: digital output 0 of the server's robot (on = closed)
        _run(page, lambda: page.session.gripper(False))
        assert twin.digital_outputs[0] and page.error == ""
        _run(page, lambda: page.session.gripper(True))
        assert not twin.digital_outputs[0]
        _run(page, lambda: page.session.gripper(False))
        assert twin.digital_outputs[0]

        # save the program, move away, reload it and play it: the robot ends at the taught pose
        page.path_text.value = str(tmp_path / "taught.json")
        _run(page, page._save_program)
        assert page.error == "" and (tmp_path / "taught.json").is_file()
        _run(page, page.session.clear)
        _run(page, lambda: page.session.gripper(True))
        _push(srv, hand, (0.0, 0.0, -20.0))
        _wait_rest(page, srv, hand)
        away = kinematics.tcp_pose(twin.model, _server_q(srv))[:3, 3]
        assert np.linalg.norm(away - np.array(step.position)) > 2e-3
        assert not twin.digital_outputs[0]
        _run(page, page._load_program)
        assert page.error == "" and len(page.session.program.moves) == 1
        _run(page, page._play)
        assert page.error == "" and page.session.mode == PLAY
        _wait_for(lambda: page.session.mode, lambda mode: mode == TEACH)  # the program played to its end
        assert page.played.startswith("played 1/1 poses")
        reached = kinematics.tcp_pose(twin.model, _server_q(srv))[:3, 3]
        assert np.linalg.norm(reached - np.array(step.position)) < 5e-4
        assert twin.digital_outputs[0]  # the program's gripper close
        assert client.mode == "servo_joints"
    finally:
        h.close()
    # closing the page left DirectServo and ended the session cleanly
    assert not client.connected and client.mode == "idle"
    assert srv.controller.mode is Mode.IDLE
    _wait_for(lambda: srv.connected, lambda connected: not connected)


def test_cli_serves_the_real_robot_page_and_hands_the_robot_back(cell, cli):
    srv, _, _ = cell
    sessions0 = srv.sessions
    r = cli("view", "teach", "--kst", f"127.0.0.1:{srv.address[1]}", "--port", _free_port(), "--serve-for", "0.5")
    assert r.code == 0, r.output
    assert "safecobot view (teach, real robot): open http://127.0.0.1:" in r.output
    assert srv.sessions == sessions0 + 1
    _wait_for(lambda: srv.connected, lambda connected: not connected)
    assert srv.controller.mode is Mode.IDLE


def test_ctrl_c_hands_the_robot_back(cell):
    """``safecobot view teach --kst`` as its own process: Ctrl-C (SIGINT) leaves DirectServo and disconnects."""
    srv, _, _ = cell
    sessions0 = srv.sessions
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "safecobot.apps.cli",
            "view",
            "teach",
            "--kst",
            f"127.0.0.1:{srv.address[1]}",
            "--port",
            str(_free_port()),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    try:
        _wait_for(lambda: "".join(lines), lambda out: "(Ctrl-C to stop)" in out or proc.poll() is not None)
        assert srv.sessions == sessions0 + 1 and srv.controller.mode is Mode.SERVO_JOINTS  # connected, DirectServo
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(WAIT)
    out = "".join(lines)
    assert proc.returncode == 0, out
    assert "safecobot view (teach, real robot): open http://127.0.0.1:" in out and "Traceback" not in out
    _wait_for(lambda: srv.connected, lambda connected: not connected)
    assert srv.controller.mode is Mode.IDLE


def test_connection_failure_is_a_clear_error(cli):
    closed = _free_port()  # nothing listens there
    with pytest.raises(DeviceConnectionError, match=f"cannot connect to the KST server at 127.0.0.1:{closed}"):
        kst_teach_session("127.0.0.1", closed)
    with pytest.raises(DeviceConnectionError, match="KST server"):
        open_viewer("teach", port=_free_port(), kst=f"127.0.0.1:{closed}")
    r = cli("view", "teach", "--kst", f"127.0.0.1:{closed}", "--port", _free_port(), "--serve-for", "0.5")
    assert r.code == 2 and f"cannot connect to the KST server at 127.0.0.1:{closed}" in r.output, r.output
    assert "Traceback" not in r.output and r.err.strip().count("\n") == 0
    r = cli("view", "teach", "--kst", "127.0.0.1:port", "--port", _free_port())
    assert r.code == 2 and "--kst: the port must be an integer" in r.output
    r = cli("view", "avoid-arm", "--kst", "127.0.0.1", "--port", _free_port())
    assert r.code == 2 and "--kst applies to teach mode only" in r.output
    r = cli("view", "teach", "--kst", "127.0.0.1", "--fast", "--port", _free_port())
    assert r.code == 2 and "--fast applies to the twin's teach mode only" in r.output


def test_a_lost_connection_stops_the_loop_with_a_message_not_a_crash(tmp_path):
    srv = KstServer(twin_teach_session().robot, port=0).start()
    try:
        h = open_viewer("teach", port=_free_port(), kst=f"127.0.0.1:{srv.address[1]}", out=str(tmp_path))
        _run(h.page, lambda: None)  # the loop runs
    finally:
        srv.stop()  # the robot's server goes away under the page
    try:
        page = h.page
        _wait_for(lambda: page._thread.is_alive(), lambda alive: not alive)
        assert "the robot loop stopped" in page.error and "KST server" in page.error
        assert not page.session.robot.connected
    finally:
        h.close()  # nothing left to hand back: no error either
