"""Precision hand-guiding (sec. 4.1): SVD pseudo-inverse, Alg. 4.1, joint-limit scaling with re-solve, EEF mode."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.control.handguide import LINEAR, HandGuidingTool, PreciseHandGuiding, PreciseHandGuidingConfig, pinv_svd
from safecobot.errors import (
    ConfigurationError,
    InputShapeError,
    InputValueError,
    JointLimitError,
    NonFiniteError,
)

TOOL_T = np.eye(4)
TOOL_T[2, 3] = 0.12
MASS, COM = 1.2, np.array([0.0, 0.0, -0.05])


def _setup(config=PreciseHandGuidingConfig(), q=None):
    m = sc.robots.iiwa14("media_flange_electric", tool=TOOL_T)
    tool = HandGuidingTool.at_flange(m, MASS, COM)
    g = PreciseHandGuiding(m, tool, config)
    q = sc.robots.HOME.copy() if q is None else q
    g.reset(q)
    return m, tool, g, q


def flange_wrench(tool, R_b_e, f_b, m_b=None):
    """What Robot.flange_wrench() reads for a hand force f_b (base frame) at the handle and the tool weight."""
    m_b = np.zeros(3) if m_b is None else m_b
    R_b_s = R_b_e @ tool.R_e_s
    f_s, m_s, w_s = R_b_s.T @ f_b, R_b_s.T @ m_b, R_b_s.T @ tool.weight_b
    return -np.concatenate([f_s + w_s, m_s + np.cross(tool.p_e_s, f_s) + np.cross(tool.com_s, w_s)])


def test_svd_pseudo_inverse_matches_numpy(rng):
    for shape in ((6, 7), (6, 6), (3, 7)):
        J = rng.normal(size=shape)
        np.testing.assert_allclose(pinv_svd(J), np.linalg.pinv(J), atol=1e-12)
    J = rng.normal(size=(6, 7))
    J[5] = J[4]  # rank 5
    np.testing.assert_allclose(pinv_svd(J, 1e-10), np.linalg.pinv(J, rcond=1e-10), atol=1e-9)


def _step(g, m, tool, q, f_b, m_b=None):
    R = sc.kinematics.tcp_pose(m, q)[:3, :3]
    return g.step(q, flange_wrench(tool, R, f_b, m_b))


def test_a_push_along_y_moves_the_eef_on_a_line_with_the_coulomb_speed():
    m, tool, g, q = _setup()
    T0 = sc.kinematics.tcp_pose(m, q)
    f = np.array([1.5, 20.0, -2.0])  # off-axis components are ignored
    for _ in range(500):
        q, info = _step(g, m, tool, q, f)
    T = sc.kinematics.tcp_pose(m, q)
    assert info.group == LINEAR and info.axis == 1 and info.converged
    assert (T[1, 3] - T0[1, 3]) == pytest.approx(500 * 1e-3 * (20.0 - 8.1) / 120.0, rel=1e-6)
    assert abs(T[0, 3] - T0[0, 3]) < 1e-8 and abs(T[2, 3] - T0[2, 3]) < 1e-8
    assert np.linalg.norm(sc.kinematics.rotation_vector(T[:3, :3] @ T0[:3, :3].T)) < 1e-8
    assert info.residual <= 1e-8


def test_below_the_threshold_the_robot_holds_and_tool_weight_alone_does_not_move_it():
    m, tool, g, q = _setup()
    for _ in range(50):
        q2, info = _step(g, m, tool, q, np.array([0.0, 0.0, 5.0]))
    np.testing.assert_array_equal(q2, q)
    assert not info.moving


def test_moments_turn_the_eef_axis_or_roll_about_it():
    m, tool, g, q = _setup()
    T0 = sc.kinematics.tcp_pose(m, q)
    z = T0[:3, 2]
    for _ in range(200):
        q, info = _step(g, m, tool, q, np.zeros(3), 1.5 * z)  # roll about the EEF axis
    T = sc.kinematics.tcp_pose(m, q)
    rv = sc.kinematics.rotation_vector(T[:3, :3] @ T0[:3, :3].T)
    assert info.group == 3
    np.testing.assert_allclose(rv / np.linalg.norm(rv), z, atol=1e-6)
    np.testing.assert_allclose(T[:3, 3], T0[:3, 3], atol=1e-8)


def test_eef_referenced_mode_moves_along_the_tool_axis():
    m, tool, g, q = _setup(PreciseHandGuidingConfig(frame="eef"))
    T0 = sc.kinematics.tcp_pose(m, q)
    z = T0[:3, 2]
    for _ in range(200):
        q, _info = _step(g, m, tool, q, 15.0 * z + np.array([2.0, 0.0, 0.0]))
    d = sc.kinematics.tcp_pose(m, q)[:3, 3] - T0[:3, 3]
    np.testing.assert_allclose(d / np.linalg.norm(d), z, atol=1e-6)  # a few nm over 11.5 mm
    g.set_frame("base")  # requested while moving: applied once the EEF is at rest
    assert g.frame == "eef"
    _step(g, m, tool, q, np.zeros(3))
    assert g.frame == "base"


def test_near_a_joint_limit_the_push_gets_harder_and_the_limit_is_never_passed():
    m, tool, g, q = _setup()
    # joint 4 (elbow) near its lower limit: push the EEF towards the base, which bends the elbow further
    q = sc.robots.HOME.copy()
    q[3] = m.q_min[3] + np.radians(12.0)
    g.reset(q)
    T0 = sc.kinematics.tcp_pose(m, q)
    warned, alphas = False, []
    d = -T0[:3, 3] / np.linalg.norm(T0[:3, 3])
    axis = int(np.argmax(np.abs(d)))
    f = np.zeros(3)
    f[axis] = 30.0 * np.sign(d[axis])
    for _ in range(6000):
        q, info = _step(g, m, tool, q, f)
        assert np.all(q >= m.q_min) and np.all(q <= m.q_max)
        warned |= info.limit_warning
        alphas.append(info.alpha)
        if info.limit_warning:
            assert info.alpha < 1.0
    assert warned and alphas[-1] < 0.05
    assert np.min(np.minimum(q - m.q_min, m.q_max - q)) > 0.0
    # pushing the other way is free again
    q, info = _step(g, m, tool, q, -f)
    assert info.alpha == pytest.approx(1.0) and info.moving


def test_stale_readings_hold_and_bad_readings_raise():
    m, tool, g, q = _setup()
    R = sc.kinematics.tcp_pose(m, q)[:3, :3]
    w = flange_wrench(tool, R, np.array([0.0, 25.0, 0.0]))
    q2, info = g.step(q, w, t=1.0, wrench_time=0.9)
    assert info.stale and np.array_equal(q2, q)
    with pytest.raises(NonFiniteError, match="wrench holds NaN"):
        g.step(q, np.full(6, np.nan))
    with pytest.raises(InputShapeError, match=r"wrench must have shape \(6,\)"):
        g.step(q, np.zeros(5))
    q_out = q.copy()
    q_out[3] = m.q_max[3] + 0.1
    with pytest.raises(JointLimitError, match=r"q_init\[3\] = .* lies outside joint 4's limits"):
        g.step(q, w, q_init=q_out)
    with pytest.raises(ConfigurationError, match=r"PreciseHandGuidingConfig\.frame must be one of 'base', 'eef'"):
        PreciseHandGuidingConfig(frame="tool")
    with pytest.raises(ConfigurationError, match=r"PreciseHandGuidingConfig\.max_iterations must be an integer >= 1"):
        PreciseHandGuidingConfig(max_iterations=0)
    with pytest.raises(ConfigurationError, match=r"PreciseHandGuidingConfig\.dt must be finite"):
        PreciseHandGuidingConfig(dt=np.inf)
    with pytest.raises(InputValueError, match="frame must be one of"):
        g.set_frame("tool")


def test_command_is_resynchronised_when_the_robot_is_elsewhere():
    m, tool, g, q = _setup()
    far = q.copy()
    far[0] += 0.2
    _, info = _step(g, m, tool, far, np.zeros(3))
    assert info.resynced
    np.testing.assert_allclose(g.command, far)


def test_feedback_seed_follows_alg_4_1_from_the_measurement():
    m, tool, g, q = _setup(PreciseHandGuidingConfig(seed="feedback"))
    T0 = sc.kinematics.tcp_pose(m, q)
    for _ in range(100):  # an ideal servo: the measurement is the last command
        q, info = _step(g, m, tool, q, np.array([0.0, 0.0, 18.0]))
    d = sc.kinematics.tcp_pose(m, q)[:3, 3] - T0[:3, 3]
    assert d[2] == pytest.approx(100 * 1e-3 * (18.0 - 8.1) / 120.0, rel=1e-5)
    assert np.linalg.norm(d[:2]) < 1e-6 and not info.resynced
