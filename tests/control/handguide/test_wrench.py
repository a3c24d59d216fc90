"""Hand-guiding force and moment (eqs. 4.1-4.10): exact compensation of a known tool on the twin."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.control.handguide import HandGuidingTool, hand_wrench, sensor_reading_from_flange_wrench
from safecobot.errors import ConfigurationError, InputShapeError, NonFiniteError
from safecobot.sim import ToolLoad, TwinRobot

TOOL_T = np.eye(4)
TOOL_T[:3, 3] = (0.01, -0.02, 0.12)


def _model():
    return sc.robots.iiwa14("media_flange_electric", tool=TOOL_T)


def _synthetic_reading(tool, R_b_e, f_b, m_b):
    """Wrench on the sensor for a hand force f_b and moment m_b (base frame) at the handle plus the tool weight."""
    R_b_s = R_b_e @ tool.R_e_s
    f_s, m_s, w_s = R_b_s.T @ f_b, R_b_s.T @ m_b, R_b_s.T @ tool.weight_b
    return np.concatenate([f_s + w_s, m_s + np.cross(tool.p_e_s, f_s) + np.cross(tool.com_s, w_s)])


def test_synthetic_reading_is_inverted_exactly(rng):
    m = _model()
    tool = HandGuidingTool.at_flange(m, 1.7, (0.02, 0.01, -0.04))
    for _ in range(20):
        q = rng.uniform(m.q_min, m.q_max)
        R = sc.kinematics.tcp_pose(m, q)[:3, :3]
        f, mo = rng.normal(0, 10, 3), rng.normal(0, 1, 3)
        f_e, f_b, m_e = hand_wrench(_synthetic_reading(tool, R, f, mo), R, tool)
        np.testing.assert_allclose(f_b, f, atol=1e-10)
        np.testing.assert_allclose(f_e, R.T @ f, atol=1e-10)
        np.testing.assert_allclose(R @ m_e, mo, atol=1e-10)


@pytest.mark.parametrize(
    "q",
    [
        np.deg2rad([0, 20, 0, -70, 0, 90, 0]),
        np.deg2rad([30, -40, 50, -90, 60, 45, -30]),
        np.deg2rad([-60, 60, -30, 80, -90, -70, 100]),
    ],
)
def test_tool_weight_is_compensated_on_the_twin(q):
    m = _model()
    load = ToolLoad(1.5, (0.01, 0.02, -0.05), np.diag([4e-3, 4e-3, 2e-3]))
    twin = TwinRobot(m, tool=load, q0=q)
    twin.command_joint_positions(q)
    twin.step(800)
    tool = HandGuidingTool.at_flange(m, load.mass, load.com)
    R = sc.kinematics.tcp_pose(m, twin.joint_positions())[:3, :3]
    reading = sensor_reading_from_flange_wrench(twin.flange_wrench())
    _, f_b, m_e = hand_wrench(reading, R, tool)
    assert np.abs(f_b).max() < 0.05 and np.abs(m_e).max() < 0.01  # raw weight is 14.7 N
    assert np.linalg.norm(reading[:3]) == pytest.approx(1.5 * 9.81, rel=2e-3)


def test_a_push_at_the_handle_is_measured_on_the_twin():
    m = _model()
    q = sc.robots.HOME
    load = ToolLoad(1.0, (0.0, 0.0, -0.04), np.eye(3) * 2e-3)
    twin = TwinRobot(m, tool=load, q0=q)
    twin.command_joint_positions(q)
    twin.step(300)
    body, site = twin.mj.body("tool").id, twin.mj.site("tcp").id
    F = np.array([5.0, -12.0, 3.0])
    r = twin.data.site_xpos[site] - twin.data.xipos[body]
    twin.data.xfrc_applied[body, :3] = F
    twin.data.xfrc_applied[body, 3:] = np.cross(r, F)  # the force acts at the handle
    twin.step(1500)
    tool = HandGuidingTool.at_flange(m, load.mass, load.com)
    R = sc.kinematics.tcp_pose(m, twin.joint_positions())[:3, :3]
    _, f_b, m_e = hand_wrench(sensor_reading_from_flange_wrench(twin.flange_wrench()), R, tool)
    np.testing.assert_allclose(f_b, F, atol=0.05)
    assert np.abs(m_e).max() < 0.01


def test_bad_input_is_refused():
    tool = HandGuidingTool()
    with pytest.raises(InputShapeError):
        hand_wrench(np.zeros(5), np.eye(3), tool)
    with pytest.raises(NonFiniteError):
        hand_wrench([np.nan, 0, 0, 0, 0, 0], np.eye(3), tool)
    with pytest.raises(ConfigurationError, match=r"HandGuidingTool\.mass must be >= 0"):
        HandGuidingTool(mass=-1.0)
    with pytest.raises(ConfigurationError, match=r"HandGuidingTool\.R_e_s must be a rotation matrix"):
        HandGuidingTool(R_e_s=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ConfigurationError, match=r"HandGuidingTool.p_e_s must have shape \(3,\)"):
        HandGuidingTool(p_e_s=np.zeros(2))
