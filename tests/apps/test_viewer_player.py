"""Program playback through the Robot protocol only: joint targets from IK, speed limits, gripper outputs."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot import kinematics, robots
from safecobot.apps.viewer.player import QUINTIC_PEAK, PlayerConfig, ProgramPlayer, move_duration, quintic
from safecobot.control.program import GripperStep, MoveStep, Program
from safecobot.errors import ConfigurationError, InputTypeError, InputValueError, UnreachablePoseError
from safecobot.robots import Robot


class ProtocolOnlyRobot:
    """A perfect robot that offers the Robot protocol and nothing else (as the KST client does)."""

    def __init__(self, model, q0) -> None:
        self.model, self.period = model, 0.001
        self._q = np.array(q0, float)
        self._t = 0.0
        self.commands: list[np.ndarray] = []
        self.outputs: list[tuple[int, bool]] = []

    def time(self):
        return self._t

    def joint_positions(self):
        return self._q.copy()

    def joint_velocities(self):
        return np.zeros(self.model.n)

    def measured_torques(self):
        return np.zeros(self.model.n)

    def external_torques(self):
        return np.zeros(self.model.n)

    def flange_wrench(self):
        return np.zeros(6)

    def command_joint_positions(self, q):
        self.commands.append(np.array(q, float))

    def command_joint_velocities(self, qd):
        raise AssertionError("the player streams positions")

    def set_digital_output(self, index, value):
        self.outputs.append((index, bool(value)))

    def step(self):
        self._q = self.commands[-1].copy()
        self._t += self.period

    def __getattr__(self, name):  # anything beyond the protocol is a bug in the player
        raise AssertionError(f"the player used {name!r}, which is not in the Robot protocol")


def _program(model, qs, gripper_after=0):
    steps = []
    for i, q in enumerate(qs):
        steps.append(MoveStep.from_pose(kinematics.tcp_pose(model, q), q, f"P{i + 1}"))
        if i == gripper_after:
            steps.append(GripperStep(False, 2))
    return Program(tuple(steps), "iiwa14", model.n)


def test_plays_every_pose_within_the_speed_limit():
    model = robots.iiwa14()
    qs = [robots.HOME + d for d in (np.full(7, 0.2), np.full(7, -0.1), np.zeros(7))]
    robot = ProtocolOnlyRobot(model, robots.HOME)
    assert isinstance(robot, Robot)
    cfg = PlayerConfig(speed_fraction=0.3)
    player = ProgramPlayer(robot, _program(model, qs), cfg)
    player.run()
    assert player.done and player.step_name == "done"
    assert len(player.reached) == 3
    for T, q in zip(player.reached, qs):
        np.testing.assert_allclose(T, kinematics.tcp_pose(model, q), atol=1e-6)
    cmds = np.array(robot.commands)
    per_cycle = np.abs(np.diff(np.vstack([robots.HOME, cmds]), axis=0))
    assert (per_cycle <= cfg.speed_fraction * model.qd_max * robot.period * (1 + 1e-9)).all()
    assert np.isfinite(cmds).all()
    assert robot.outputs == [(2, True)]  # GripperStep(open=False) on output 2: on = closed


def test_unreachable_pose_fails_before_the_robot_moves():
    model = robots.iiwa14()
    robot = ProtocolOnlyRobot(model, robots.HOME)
    far = MoveStep((3.0, 0.0, 0.5), (1.0, 0.0, 0.0, 0.0), tuple(robots.HOME), "far")
    with pytest.raises(UnreachablePoseError, match="far"):
        ProgramPlayer(robot, Program((far,), "iiwa14", 7))
    assert robot.commands == []


def test_wrong_robot_is_refused():
    robot = ProtocolOnlyRobot(robots.iiwa14(), robots.HOME)
    with pytest.raises(InputValueError, match="6 joints"):
        ProgramPlayer(robot, Program((), "", 6))
    with pytest.raises(InputTypeError, match="must be a Program"):
        ProgramPlayer(robot, "program.json")


def test_quintic_and_duration():
    q0, q1 = np.zeros(3), np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(quintic(q0, q1, 2.0, 0.0), q0)
    np.testing.assert_allclose(quintic(q0, q1, 2.0, 2.0), q1)
    np.testing.assert_allclose(quintic(q0, q1, 2.0, 9.0), q1)
    np.testing.assert_allclose(quintic(q0, q1, 2.0, 1.0), 0.5 * q1)
    limit = np.array([1.0, 1.0, 1.0])
    T = move_duration(q0, q1, limit, 0.001, 0.0)
    assert pytest.approx(QUINTIC_PEAK * 2.0, abs=1e-3) == T
    ts = np.linspace(0, T, 20001)
    v = np.abs(np.diff([quintic(q0, q1, T, t) for t in ts], axis=0)) / (ts[1] - ts[0])
    assert (v.max(axis=0) <= limit + 1e-6).all()
    assert move_duration(q0, q0, limit, 0.001, 0.2) == pytest.approx(0.2)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(speed_fraction=0.0),
        dict(speed_fraction=1.5),
        dict(settle=-1.0),
        dict(gripper_dwell=float("nan")),
        dict(position_tolerance=0.0),
    ],
)
def test_bad_config(kwargs):
    with pytest.raises(ConfigurationError, match=next(iter(kwargs))):
        PlayerConfig(**kwargs)


def test_plays_on_the_twin():
    from safecobot.sim import TwinRobot

    model = robots.iiwa14("media_flange_electric")
    twin = TwinRobot(model, q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    twin.step(200)
    q1 = robots.HOME + np.array([0.3, 0.1, 0.0, 0.15, 0.0, -0.1, 0.2])
    player = ProgramPlayer(twin, _program(model, [q1]), PlayerConfig(settle=0.5))
    player.run()
    assert twin.digital_outputs[2]
    np.testing.assert_allclose(player.reached[0][:3, 3], kinematics.tcp_pose(model, q1)[:3, 3], atol=2e-4)


def test_plays_through_the_kst_client():
    """The same program plays through the KST client (here against the simulated KST server on a twin)."""
    from safecobot.interfaces.kst import KstClient, KstServer
    from safecobot.sim import TwinRobot

    model = robots.iiwa14()
    twin = TwinRobot(model, q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    q1 = robots.HOME + np.array([0.1, 0.05, 0.0, 0.05, 0.0, -0.05, 0.1])
    prog = _program(model, [q1, robots.HOME])
    with KstServer(twin, port=0) as srv, KstClient(*srv.address, model=model, ack_delay=0.0) as client:
        assert isinstance(client, Robot)
        player = ProgramPlayer(client, prog, PlayerConfig(speed_fraction=0.5, settle=0.1, gripper_dwell=0.05))
        player.run()
        assert player.done and len(player.reached) == 2
        for T, q in zip(player.reached, [q1, robots.HOME]):
            np.testing.assert_allclose(T[:3, 3], kinematics.tcp_pose(model, q)[:3, 3], atol=2e-3)
    assert twin.digital_outputs[2]  # the gripper step reached the robot's output
