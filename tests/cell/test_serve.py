"""CellServer: one twin world over KST, CoLa and the IMU stream, against our own clients on loopback.

What is checked against an oracle: the empty cell's scans before the run equal
:func:`~safecobot.cell.twin.empty_cell_scans` (same seeds, so the same noise, to the millimetre of the
wire); the world does not advance and the IMUs are silent until the first motion command; then the
robot the KST client moves is the robot of the ground truth (its joints over KST equal the world's),
the coworker appears in the scans, the IMU stream starts at world time 0, and metrics.json says so.
"""

from __future__ import annotations

import json
import socket

import numpy as np
import pytest

from safecobot.cell.serve import CellServer
from safecobot.cell.twin import empty_cell_scans
from safecobot.errors import ConfigurationError
from safecobot.interfaces.imu import ImuReceiver
from safecobot.interfaces.kst import KstClient
from safecobot.interfaces.sick import TimClient
from waiting import settle

pytestmark = pytest.mark.sockets


@pytest.fixture
def served(cell_spec):
    rx = ImuReceiver(port=0)
    server = CellServer(cell_spec, seed=3, kst_port=0, tim_port=0, imu_to=("127.0.0.1", rx.port)).start()
    try:
        yield server, rx
    finally:
        server.stop()
        rx.close()


def test_before_the_first_motion_the_world_waits_and_the_scanner_sees_the_empty_cell(served, cell_spec):
    server, rx = served
    with TimClient(*server.addresses["tim"], timeout=5.0) as tim:
        tim.start_stream()
        scans = [tim.read_scan(5.0) for _ in range(3)]
    oracle = empty_cell_scans(cell_spec, server.world.scan_config, seed=3, count=max(s.scan_counter for s in scans))
    for s in scans:  # scan k of the device is row k - 1 of the empty cell's scans
        np.testing.assert_allclose(s.ranges_m, oracle[s.scan_counter - 1], atol=0.5e-3)
    assert server.world.twin.time() == 0.0 and not server.started
    assert rx.wait(0.2) == []  # the IMUs are silent


def test_the_first_motion_command_starts_one_world(served, tmp_path):
    server, rx = served
    twin = server.world.twin
    with KstClient(*server.addresses["kst"], model=server.world.model, ack_delay=0.0) as robot:
        q0 = robot.joint_positions()
        np.testing.assert_allclose(q0, twin.joint_positions(), atol=1e-12)
        qd = np.zeros(7)
        qd[0] = 0.3
        robot.command_joint_velocities(qd)  # velocity mode: the world starts
        settle(lambda: server.started, bool, timeout=10)
        for _ in range(100):
            robot.step()
        assert robot.halt()
        settle(lambda: np.abs(twin.joint_velocities()).max(), lambda v: v < 1e-4)
        q_kst = robot.joint_positions()
    np.testing.assert_allclose(q_kst, twin.joint_positions(), atol=1e-4)  # the robot of the world moved
    assert q_kst[0] - q0[0] > 0.015  # about 0.1 s at 0.3 rad/s
    first = rx.wait(5.0)
    assert first and min(r.sample.sensor_time for r in first) > 0.0  # the IMU network's clock since power-on
    names = {r.sample.name for r in first + rx.wait(0.2)}
    assert names == set(server.world.imus.names)
    truth = server.served.truth
    assert truth.cols["t"][0] == pytest.approx(0.01) and any(truth.cols["moving"]) and len(truth.cols["t"]) > 10
    with TimClient(*server.addresses["tim"], timeout=5.0) as tim:  # the coworker now stands in the cell
        scan = tim.poll()
    empty = empty_cell_scans(server.spec, server.world.scan_config, seed=3, count=1)[0]
    assert np.sum(np.abs(scan.ranges_m - empty) > 0.2) >= 3
    path = server.write_metrics(tmp_path / "serve")
    m = json.loads(path.read_text())
    assert m["started"] and m["contact"] is False and m["contact_while_moving"] is False
    assert m["min_true_distance_m"] == pytest.approx(min(truth.cols["d_true"])) and m["min_true_distance_m"] > 0.1
    assert m["kst_sessions"] == 1 and m["scans_published"] > 0 and m["imu_readings"] > 0 and m["simulated_s"] > 0.1


def test_a_port_in_use_is_refused_and_nothing_is_left_running(cell_spec):
    with socket.create_server(("127.0.0.1", 0)) as busy:
        port = busy.getsockname()[1]
        server = CellServer(cell_spec, kst_port=port, tim_port=0, imu_to=None)
        with pytest.raises(ConfigurationError, match=f"cannot listen on TCP 127.0.0.1:{port}: the port is in use"):
            server.start()
        assert not server.tim.running and not server.kst.running
        server = CellServer(cell_spec, kst_port=0, tim_port=port, imu_to=None)
        with pytest.raises(ConfigurationError, match="the port is in use"):
            server.start()
        assert not server.tim.running and not server.kst.running
    m = server.metrics()
    assert m["started"] is False and m["min_true_distance_m"] is None


# ---------------------------------------------------------------------- the command line
def test_cli_refuses_bad_values_in_one_line(capsys):
    from safecobot.apps.cli import main

    for argv, message in (
        (["serve", "cell", "palletize"], "no file or cell 'palletize'"),
        (["serve", "cell", "--kst-port", "70000"], "--kst-port must be an integer in 0..65535"),
        (["serve", "cell", "--imu-to", "localhost"], "--imu-to must be HOST:PORT"),
        (["serve", "cell", "--imu-to", "127.0.0.1:0"], "--imu-to must be HOST:PORT with a port in 1..65535"),
        (["serve", "cell", "--kst-port", "4000", "--tim-port", "4000"], "--tim-port 4000 is also the --kst-port"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, err


def test_cli_a_busy_port_is_refused_before_the_world_is_built(capsys):
    from safecobot.apps.cli import main

    with socket.create_server(("127.0.0.1", 0)) as busy:
        port = busy.getsockname()[1]
        assert main(["serve", "cell", "--kst-port", "0", "--tim-port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"--port {port}: cannot listen on 127.0.0.1:{port}" in err and len(err.strip().splitlines()) == 1


def test_cli_serves_both_ports_in_a_child_process_and_writes_the_truth_when_terminated(tmp_path):
    import signal

    from safecobot.apps.served_device import ServedDevice

    rx = ImuReceiver(port=0)
    out = tmp_path / "served"
    served = ServedDevice("cell", "assembly", "--imu-to", f"127.0.0.1:{rx.port}", "--out", str(out), "--duration", "60")
    try:
        assert set(served.addresses) == {"kst", "tim"} and served.address == served.addresses["kst"]
        assert served.addresses["kst"][1] != served.addresses["tim"][1]
        with TimClient(*served.addresses["tim"], timeout=5.0) as tim:
            assert tim.poll().n_beams == 811
        with KstClient(*served.addresses["kst"], ack_delay=0.0) as robot:
            robot.command_joint_velocities(np.zeros(7))  # starts the world
            for _ in range(200):
                robot.step()
            robot.stop()
        assert rx.wait(5.0)  # the IMU stream runs
    finally:
        code = served.stop(signal.SIGTERM)
        rx.close()
    assert code == 0, served.errors
    m = json.loads((out / "metrics.json").read_text())
    assert m["started"] and m["contact"] is False and m["kst_sessions"] == 1 and m["simulated_s"] > 0.1
    assert "min true distance" in served.output and "wrote" in served.output


def test_cli_serves_a_cell_file_too(tmp_path):
    from safecobot.apps.cli import _served_cell_spec
    from safecobot.cell.files import dump_cell, packaged

    path = tmp_path / "my-cell.toml"
    path.write_text(dump_cell(packaged("avoid-arm")))
    assert _served_cell_spec(str(path)).twin == packaged("avoid-arm").twin
    assert _served_cell_spec("assembly") == packaged("assembly")
