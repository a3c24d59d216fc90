"""The device openers against the simulated KST server, TiM and a real IMU sender on loopback: what they
return, the errors that name the device, and that a failing cell leaves nothing open."""

from __future__ import annotations

import socket
import threading
import time

import numpy as np
import pytest

from safecobot import robots
from safecobot.cell import CellSpec, ImuSpec, RobotSpec, ScannerSpec
from safecobot.cell.devices import KST_PERIOD, open_devices, open_imus, open_robot, open_scanner
from safecobot.cell.spec import robot_model
from safecobot.errors import ConfigurationError, DeviceConnectionError
from safecobot.interfaces.imu import ImuSender
from safecobot.interfaces.kst import KstServer
from safecobot.interfaces.sick import TimServer
from safecobot.robots import Robot
from safecobot.sim import TwinRobot
from waiting import settle

pytestmark = pytest.mark.sockets


@pytest.fixture
def kst():
    twin = TwinRobot(robots.iiwa14("media_flange_electric"), q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    with KstServer(twin, port=0) as server:
        yield server


@pytest.fixture
def tim():
    with TimServer(lambda: np.full(811, 3.0), port=0, scan_rate_hz=50.0) as server:
        yield server


def free_port(kind=socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def robot_spec(server, **kw) -> RobotSpec:
    return RobotSpec(kind="kst", host=server.address[0], port=server.address[1], **kw)


def test_robot_model_follows_the_spec():
    assert robot_model(RobotSpec(model="iiwa7", flange="none")).name.startswith("iiwa7")
    with pytest.raises(ConfigurationError, match="one of iiwa14, iiwa7, got 'ur5'"):
        robot_model(RobotSpec(model="ur5"))
    with pytest.raises(ConfigurationError, match="unknown flange 'bogus'"):
        robot_model(RobotSpec(flange="bogus"))


def test_open_robot_is_a_connected_robot_with_the_specs_model(kst):
    robot = open_robot(robot_spec(kst))
    try:
        assert isinstance(robot, Robot) and robot.connected and robot.period == KST_PERIOD
        assert robot.model.name == robot_model(robot_spec(kst)).name
        np.testing.assert_allclose(robot.joint_positions(), robots.HOME, atol=1e-3)
        assert kst.connected
    finally:
        robot.close()
    settle(lambda: kst.connected, lambda c: not c, timeout=5)


def test_an_unreachable_robot_names_its_address_and_what_to_check():
    port = free_port()
    with pytest.raises(DeviceConnectionError, match=rf"robot at kst://127\.0\.0\.1:{port}: .*MatlabToolboxServer"):
        open_robot(RobotSpec(kind="kst", host="127.0.0.1", port=port))
    with pytest.raises(ConfigurationError, match="kind 'kst'"):
        open_robot(RobotSpec())


def test_a_peer_that_is_no_kst_server_is_refused_and_its_session_ended():
    """Something listens but never answers: the probe times out, the client sends 'end' and closes."""
    listener = socket.create_server(("127.0.0.1", 0))
    got = []

    def serve():
        conn, _ = listener.accept()
        with conn:
            conn.settimeout(5.0)
            while (data := conn.recv(4096)) != b"":
                got.append(data)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        with pytest.raises(DeviceConnectionError, match="does not answer as a KST server"):
            open_robot(RobotSpec(kind="kst", host="127.0.0.1", port=listener.getsockname()[1]), timeout=0.3)
        t.join(5.0)
        assert not t.is_alive()  # the connection was closed
        assert b"".join(got).endswith(b"end\n")
    finally:
        listener.close()


def test_open_scanner_and_imus_follow_their_specs(tim):
    scanner = open_scanner(ScannerSpec(kind="tim", host=tim.address[0], port=tim.address[1], model="TiM561"))
    port = free_port(socket.SOCK_DGRAM)
    imus = open_imus(ImuSpec(kind="udp", bind="127.0.0.1", port=port, stale_after=1.0))
    try:
        assert scanner.angles.shape == (811,) and scanner.stale_after == ScannerSpec().stale_after
        scan = settle(lambda: scanner.poll(0.0), lambda s: s is not None, timeout=5)
        np.testing.assert_allclose(scan.ranges, 3.0)
        with ImuSender("127.0.0.1", port) as tx:
            tx.send(list(imus.names), [(1.0, 0.0, 0.0, 0.0)] * 5, 0.0)
        s = settle(lambda: imus.poll(time.monotonic()), lambda s: s is not None, timeout=5)
        np.testing.assert_allclose(s.quat_wxyz[:, 0], 1.0)
    finally:
        scanner.close()
        imus.close()
    with pytest.raises(ConfigurationError, match="kind 'tim'"):
        open_scanner(ScannerSpec())
    with pytest.raises(ConfigurationError, match="kind 'udp'"):
        open_imus(ImuSpec())


def test_open_devices_opens_the_robot_first_and_puts_the_sources_on_its_clock(kst, tim):
    port = free_port(socket.SOCK_DGRAM)
    spec = CellSpec(
        "real",
        robot=robot_spec(kst),
        scanner=ScannerSpec(kind="tim", host=tim.address[0], port=tim.address[1]),
        imus=ImuSpec(kind="udp", bind="127.0.0.1", port=port),
    )
    with open_devices(spec) as cell:
        assert cell.robot is not None and cell.scanner is not None and cell.imus is not None
        scan = settle(lambda: cell.scanner.poll(0.0), lambda s: s is not None, timeout=5)
        assert 0.0 <= scan.received <= cell.robot.time()  # the robot's clock: seconds since the connection
        cell.robot.command_joint_velocities(np.zeros(7))
        cell.robot.step()
        assert cell.robot.mode == "velocity"
    assert cell.robot is None and cell.scanner is None and cell.imus is None
    settle(lambda: kst.connected, lambda c: not c, timeout=5)  # its session ended
    assert kst.controller.mode.value == "idle"  # the close halted it (left the servo mode) before 'end'


def test_a_device_that_fails_closes_the_ones_opened_before(kst):
    spec = CellSpec(
        "real",
        robot=robot_spec(kst),
        scanner=ScannerSpec(kind="tim", host="127.0.0.1", port=free_port()),  # nothing listens
        imus=ImuSpec(kind="udp", bind="127.0.0.1", port=free_port(socket.SOCK_DGRAM)),
    )
    with pytest.raises(DeviceConnectionError, match=r"scanner at tim://127\.0\.0\.1"):
        open_devices(spec)
    settle(lambda: kst.connected, lambda c: not c, timeout=5)  # the robot's session was ended
    assert kst.sessions == 1
    # the IMU port was never bound: it is free
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", spec.imus.port))


def test_background_scans_are_consecutive_new_scans(tim):
    from safecobot.cell.devices import background_scans
    from safecobot.errors import StaleScanError

    with open_scanner(ScannerSpec(kind="tim", host=tim.address[0], port=tim.address[1])) as scanner:
        scans = background_scans(scanner, 5)
        assert scans.shape == (5, 811)
        np.testing.assert_allclose(scans, 3.0)
        assert scanner.stats().delivered >= 5
    with pytest.raises(ConfigurationError, match="count must be an int >= 1"):
        background_scans(scanner, 0)
    with pytest.raises(StaleScanError, match="0 of the 3 scans of the empty cell"):
        background_scans(scanner, 3, timeout=0.3)  # closed: no scan comes


def test_a_robot_stop_halts_and_leaves_the_servo(kst):
    robot = open_robot(robot_spec(kst), robot_model(robot_spec(kst)))
    try:
        robot.command_joint_velocities(np.zeros(7))
        robot.step()
        assert robot.stop() is True and robot.mode == "idle"
        assert kst.controller.mode.value == "idle"
    finally:
        robot.close()
