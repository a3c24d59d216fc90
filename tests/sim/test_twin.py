"""The twin backend: servo behaviour, torques, wrench, command validation, pacing."""

import time

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError, InputValueError, JointLimitError, NonFiniteError
from safecobot.robots import Robot
from safecobot.sim import ToolLoad
from safecobot.sim.twin import RealTimePacer, TwinRobot


def test_implements_the_robot_protocol():
    assert isinstance(TwinRobot(sc.robots.iiwa14()), Robot)


def test_holds_the_home_pose_against_gravity():
    m = sc.robots.iiwa14()
    twin = TwinRobot(m, q0=sc.robots.HOME)
    twin.command_joint_positions(sc.robots.HOME)
    for _ in range(1000):
        twin.step()
    assert twin.time() == pytest.approx(1.0)
    assert np.abs(twin.joint_positions() - sc.robots.HOME).max() < 2e-3
    # at rest the drives deliver the gravity torques, and the external estimate is ~0
    np.testing.assert_allclose(
        twin.measured_torques(), sc.dynamics.gravity_torques(m, twin.joint_positions()), atol=0.05
    )
    assert np.abs(twin.external_torques()).max() < 0.05


def test_tracks_a_streamed_trajectory_within_the_speed_limit():
    m = sc.robots.iiwa7()
    twin = TwinRobot(m, q0=np.zeros(7))
    t = np.arange(1, 1501) * 1e-3
    traj = 0.3 * np.sin(2 * np.pi * 0.5 * t)[:, None] * np.ones(7)
    for q in traj:
        twin.command_joint_positions(q)
        twin.step()
    assert np.abs(twin.joint_positions() - traj[-1]).max() < 0.02


def test_external_torque_estimate_sees_a_push_at_the_tcp():
    m = sc.robots.iiwa14()
    twin = TwinRobot(m, q0=sc.robots.HOME, tool=ToolLoad(1.0, (0, 0, 0.05), np.eye(3) * 1e-3))
    twin.command_joint_positions(sc.robots.HOME)
    for _ in range(500):
        twin.step()
    force = np.array([0.0, 20.0, 0.0])  # 20 N sideways at the tool body origin (the flange)
    body = twin.mj.body("tool").id
    twin.data.xfrc_applied[body, :3] = force
    for _ in range(1500):
        twin.step()
    q = twin.joint_positions()
    J = sc.kinematics.jacobian(m, q, link=7, point=m.flange[:3, 3])
    # xfrc acts at the body's COM; compare with the torque it produces there
    com = twin.data.xipos[body] - twin.layout.robot_base()
    T7 = sc.kinematics.link_frames(m, q)[6]
    Jc = sc.kinematics.jacobian(m, q, link=7, point=T7[:3, :3].T @ (com - T7[:3, 3]))
    expected = Jc[:3].T @ force
    np.testing.assert_allclose(twin.external_torques(), expected, atol=0.3)
    assert np.abs(J[:3].T @ force).max() > 5.0  # the push is clearly visible


def test_flange_sensor_weighs_the_tool():
    twin = TwinRobot(sc.robots.iiwa14(), tool=ToolLoad(2.0, (0, 0, 0.05), np.eye(3) * 1e-3))
    twin.command_joint_positions(np.zeros(7))
    for _ in range(500):
        twin.step()
    w = twin.flange_wrench()
    assert w[2] == pytest.approx(2.0 * 9.81, rel=1e-2) and abs(w[0]) < 0.1 and abs(w[1]) < 0.1


def test_commands_are_validated_and_never_applied_when_bad():
    m = sc.robots.iiwa14()
    twin = TwinRobot(m)
    with pytest.raises(NonFiniteError):
        twin.command_joint_positions([0, 0, np.nan, 0, 0, 0, 0])
    beyond = np.zeros(7)
    beyond[1] = np.deg2rad(125)
    with pytest.raises(JointLimitError, match="joint 2"):
        twin.command_joint_positions(beyond)
    jump = np.zeros(7)
    jump[0] = 0.01  # 10 rad/s at 1 kHz
    with pytest.raises(JointLimitError, match="speed limit"):
        twin.command_joint_positions(jump)
    np.testing.assert_array_equal(twin.target, np.zeros(7))
    with pytest.raises(JointLimitError, match="velocity"):
        twin.command_joint_velocities(np.full(7, 5.0))
    with pytest.raises(InputValueError, match=r"digital output index must be 0\.\.7"):
        twin.set_digital_output(9, True)
    twin.set_digital_output(2, True)
    assert twin.digital_outputs[2]


def test_velocity_commands_stop_at_the_joint_limit():
    m = sc.robots.planar(2)
    twin = TwinRobot(m, q0=[m.q_max[0] - 0.001, 0.0])
    twin.command_joint_velocities([1.0, 0.0])
    with pytest.raises(JointLimitError):
        for _ in range(10):
            twin.step()
    assert twin.target[0] <= m.q_max[0]


@pytest.mark.sockets
def test_pacer_keeps_the_period_and_counts_missed_deadlines():
    pacer = RealTimePacer(0.002)
    t0 = time.perf_counter()
    for _ in range(50):
        pacer.wait()
    elapsed = time.perf_counter() - t0
    assert 0.098 <= elapsed < 0.5
    assert pacer.report.cycles == 50
    time.sleep(0.02)  # a stall of 10 periods
    pacer.wait()
    assert pacer.report.missed_deadlines >= 1


def test_pacer_settings_are_checked():
    with pytest.raises(ConfigurationError, match="period must be a finite number > 0 s"):
        RealTimePacer(0.0)
    with pytest.raises(ConfigurationError, match="spin"):
        RealTimePacer(0.001, spin=-1.0)


def _walking_cell(compiled: bool):
    from safecobot.sim import Coworker, Walk

    cw = Coworker(script=(Walk(((1.2, 1.2), (-1.2, 1.2)), speed=1.2),), seed=3)
    m = sc.robots.iiwa14()
    if compiled:
        twin = TwinRobot(m, coworker=cw, q0=sc.robots.HOME)
    else:
        twin = TwinRobot(m, parts=(cw.mjcf_part(),), hooks=(cw.apply,), q0=sc.robots.HOME)
    return twin


def test_compiled_cycles_equal_python_cycles_bit_for_bit():
    """step(n) with the coworker moved in the compiled loop == n Python steps with Coworker.apply as a hook."""
    fast, slow = _walking_cell(True), _walking_cell(False)
    q = sc.robots.HOME.copy()
    for twin in (fast, slow):
        twin.command_joint_velocities(np.linspace(-0.3, 0.3, 7))
    fast.step(137)
    fast.step(0)
    for _ in range(137):
        slow.step()
    for attr in ("qpos", "qvel", "qacc", "mocap_pos", "mocap_quat", "sensordata", "ctrl"):
        np.testing.assert_array_equal(getattr(fast.data, attr), getattr(slow.data, attr), err_msg=attr)
    assert fast.time() == slow.time()
    np.testing.assert_array_equal(fast.target, slow.target)
    np.testing.assert_array_equal(fast.flange_wrench(), slow.flange_wrench())
    assert not np.array_equal(fast.joint_positions(), q)  # it moved


def test_sensor_log_holds_every_cycle():
    a, b = _walking_cell(True), _walking_cell(True)
    for twin in (a, b):
        twin.command_joint_positions(sc.robots.HOME)
    log = np.empty((25, a.mj.nsensordata))
    a.step(25, sensor_log=log)
    rows = []
    for _ in range(25):
        b.step()
        rows.append(b.data.sensordata.copy())
    np.testing.assert_array_equal(log, np.array(rows))
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    with pytest.raises(sc.errors.InputShapeError, match="sensor_log"):
        a.step(3, sensor_log=np.empty((2, a.mj.nsensordata)))
    with pytest.raises(sc.errors.InputShapeError, match="sensor_log"):
        a.step(2, sensor_log=np.empty((2, a.mj.nsensordata), dtype=np.float32))
    with pytest.raises(sc.errors.InputValueError, match="cycles"):
        a.step(-1)
    with pytest.raises(sc.errors.InputTypeError):
        a.step(2.0)


def test_a_velocity_command_stops_a_compiled_run_at_the_limit_cycle():
    m = sc.robots.planar(2)
    twin = TwinRobot(m, q0=[m.q_max[0] - 0.0105, 0.0])
    twin.command_joint_velocities([1.0, 0.0])  # 1 mrad a cycle: 10 cycles fit, the 11th would cross
    with pytest.raises(JointLimitError, match="after 10 of 50 cycles"):
        twin.step(50)
    assert twin.time() == pytest.approx(0.010)
    assert twin.target[0] == pytest.approx(m.q_max[0] - 0.0005)
    assert twin.mj.opt.disableflags == 0  # sensors back on after the error


def test_coworker_must_be_a_coworker():
    with pytest.raises(sc.errors.InputTypeError, match="Coworker"):
        TwinRobot(sc.robots.iiwa14(), coworker="someone")


def test_the_twins_gravity_compensation_equals_mujocos_gravcomp():
    """Servo target + g(q)/kp (safecobot.dynamics, tool included) == MuJoCo's gravcomp through the actuators."""
    from safecobot.sim import load_cell

    m = sc.robots.iiwa14()
    tool = ToolLoad(1.5, (0.0, 0.02, 0.06), np.eye(3) * 2e-3)
    twin = TwinRobot(m, q0=sc.robots.HOME, tool=tool)
    mj, d = load_cell(m, tool=tool)  # MuJoCo's gravcomp bodies
    assert mj.body_gravcomp.any() and not twin.mj.body_gravcomp.any()
    rng = np.random.default_rng(7)
    target = sc.robots.HOME + rng.uniform(-0.001, 0.001, 7)
    twin.command_joint_positions(target)
    twin.data.qvel[:7] = rng.uniform(-0.2, 0.2, 7)
    d.qpos[:7], d.qvel[:7], d.ctrl[:] = twin.data.qpos[:7], twin.data.qvel[:7], target
    mujoco.mj_forward(mj, d)
    twin.step()
    np.testing.assert_allclose(twin.data.qfrc_actuator[:7], d.qfrc_actuator[:7], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(twin.data.qacc[:7], d.qacc[:7], rtol=1e-7, atol=1e-7)
