"""Teach mode on the twin: jog through the precision hand-guiding controller, save exact poses, play back."""

from __future__ import annotations

import numpy as np
import pytest

from safecobot import kinematics
from safecobot.apps.viewer.teach import PLAY, TEACH, JogConfig, twin_teach_session
from safecobot.control.program import GripperStep, Program, load_program, save_program
from safecobot.errors import ConfigurationError, DeviceTimeoutError, InputValueError


@pytest.fixture(scope="module")
def taught(tmp_path_factory):
    s = twin_teach_session()
    start = s.tcp_pose()[:3, 3].copy()
    poses = []
    for axis in ("+x", "+y", "-z"):
        s.jog(axis)
        s.run_until_rest()
        poses.append(s.save_pose())
    s.gripper(False)
    return s, start, poses


def test_jogs_move_along_one_axis_only(taught):
    _, start, poses = taught
    p = np.array([start] + [m.position for m in poses])
    for d, (axis, sign) in zip(np.diff(p, axis=0), ((0, 1), (1, 1), (2, -1))):
        assert sign * d[axis] > 0.03  # 20 N for 0.6 s moves ~4-6 cm
        assert np.abs(np.delete(d, axis)).max() < 5e-5  # precision: off-axis below 0.05 mm


def test_saved_poses_are_exact(taught):
    s, _, poses = taught
    last = poses[-1]
    np.testing.assert_allclose(last.pose(), kinematics.tcp_pose(s.model, np.array(last.q)), atol=1e-12)
    np.testing.assert_allclose(last.q, s.robot.joint_positions(), atol=1e-5)
    assert [m.name for m in s.program.moves] == ["P1", "P2", "P3"]
    assert isinstance(s.program.steps[-1], GripperStep) and s.robot.digital_outputs[0] and not s.gripper_open


def test_save_load_play(taught, tmp_path):
    s, _, poses = taught
    path = save_program(s.program, tmp_path / "p.json")
    s.jog("+z")
    s.run_until_rest()
    s.robot.set_digital_output(0, False)
    s.load(load_program(path))
    player = s.play()
    assert s.mode == PLAY
    with pytest.raises(ConfigurationError, match="teach mode"):
        s.jog("+x")
    s.run_until_rest(20.0)
    assert s.mode == TEACH and player.done
    for T, m in zip(player.reached, poses):
        assert np.linalg.norm(T[:3, 3] - np.array(m.position)) < 5e-5
    assert s.robot.digital_outputs[0]
    # back in teach mode the robot holds where the program ended
    for _ in range(300):
        s.tick()
    assert np.linalg.norm(s.tcp_pose()[:3, 3] - np.array(poses[-1].position)) < 5e-5


def test_errors():
    s = twin_teach_session("iiwa7")
    with pytest.raises(InputValueError, match="axis"):
        s.jog("x")
    with pytest.raises(ConfigurationError, match="no poses"):
        s.play()
    with pytest.raises(InputValueError, match="6 joints, the robot has 7"):
        s.load(Program((), "", 6))
    s.save_pose()
    s.clear()
    assert s.program.steps == ()
    with pytest.raises(ConfigurationError, match="iiwa14 or iiwa7"):
        twin_teach_session("ur5")
    with pytest.raises(ConfigurationError, match="force"):
        JogConfig(force=100.0)
    with pytest.raises(ConfigurationError, match="duration"):
        JogConfig(duration=0.1)
    s.jog("+x")  # a push that is still going: the robot cannot rest within a few cycles
    with pytest.raises(DeviceTimeoutError, match=r"did not come to rest within 0\.005 s"):
        s.run_until_rest(0.005)


def test_a_real_robot_session_has_no_virtual_hand():
    """On a real robot (here the twin without the hand) jog is refused: the operator pushes the handle."""
    from safecobot.apps.viewer.teach import TeachSession

    s0 = twin_teach_session()
    s = TeachSession(s0.robot, s0.guide.tool, None)
    with pytest.raises(ConfigurationError, match="real robot"):
        s.jog("+x")
