"""Null-space contact navigation (sec. 4.2, eqs. 4.25-4.31)."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.control.handguide import (
    ContactConfig,
    ContactHandGuiding,
    HandGuidingTool,
    PreciseHandGuiding,
    null_space_velocity,
    sensor_weight_torques,
)
from safecobot.errors import ConfigurationError, InputTypeError
from safecobot.sim import ToolLoad, TwinRobot

TOOL_T = np.eye(4)
TOOL_T[2, 3] = 0.12
LOAD = ToolLoad(1.2, (0.0, 0.0, -0.05), np.diag([4e-3, 4e-3, 2e-3]))


def _model():
    return sc.robots.iiwa14("media_flange_electric", tool=TOOL_T)


def test_null_space_velocity_leaves_the_tcp_still_to_first_order(rng):
    m = _model()
    for _ in range(10):
        q = rng.uniform(m.q_min * 0.8, m.q_max * 0.8)
        qd = null_space_velocity(m, q, rng.normal(0, 10, 7), 0.05)
        assert np.linalg.norm(sc.kinematics.jacobian(m, q) @ qd) < 1e-10 * max(1.0, np.linalg.norm(qd))
        dt = 1e-3
        T0, T1 = sc.kinematics.tcp_pose(m, q), sc.kinematics.tcp_pose(m, q + qd * dt)
        assert np.linalg.norm(T1[:3, 3] - T0[:3, 3]) < 1e-3 * (np.linalg.norm(qd) * dt) + 1e-12


def test_sensor_weight_torques_are_the_gravity_of_that_mass():
    m = _model()
    q = sc.robots.HOME
    tau = sensor_weight_torques(m, q, 0.8, (0.0, 0.0, 0.13))
    heavy = m.with_payload(0.8, np.linalg.solve(m.tcp_offset, [0, 0, 0.13, 1.0])[:3], np.eye(3) * 1e-4)
    np.testing.assert_allclose(
        -tau, sc.dynamics.gravity_torques(heavy, q) - sc.dynamics.gravity_torques(m, q), atol=1e-9
    )


def _twin(q, push=None):
    m = _model()
    twin = TwinRobot(m, tool=LOAD, q0=q)
    twin.command_joint_positions(q)
    twin.step(300)
    body, site = twin.mj.body("tool").id, twin.mj.site("tcp").id
    if push is not None:
        r = twin.data.site_xpos[site] - twin.data.xipos[body]
        twin.data.xfrc_applied[body, :3] = push
        twin.data.xfrc_applied[body, 3:] = np.cross(r, push)
    twin.step(1500)
    return m, twin


def _controller(m):
    guide = PreciseHandGuiding(m, HandGuidingTool.at_flange(m, LOAD.mass, LOAD.com))
    return ContactHandGuiding(guide, ContactConfig(modeled_payload_mass=LOAD.mass, modeled_payload_com_tcp=LOAD.com))


def test_hand_push_and_tool_weight_leave_no_contact_torque_on_the_twin():
    m, twin = _twin(sc.robots.HOME, push=np.array([4.0, 15.0, -6.0]))
    c = _controller(m)
    q = twin.joint_positions()
    tau_c, tau_fs = c.contact_torques(q, twin.flange_wrench(), twin.external_torques())
    assert np.abs(tau_fs).max() > 3.0
    assert np.abs(tau_c).max() < 0.3


def test_a_push_on_the_elbow_is_the_contact_torque_and_moves_the_null_space():
    m = _model()
    q = sc.robots.HOME
    twin = TwinRobot(m, tool=LOAD, q0=q)
    twin.command_joint_positions(q)
    twin.step(300)
    F = np.array([0.0, 25.0, 0.0])
    twin.data.xfrc_applied[twin.mj.body("link4").id, :3] = F  # at link 4's COM
    twin.step(1500)
    qm = twin.joint_positions()
    c = _controller(m)
    tau_c, _ = c.contact_torques(qm, twin.flange_wrench(), twin.external_torques())
    com = twin.data.xipos[twin.mj.body("link4").id] - twin.layout.robot_base()
    T4 = sc.kinematics.link_frames(m, qm)[3]
    J = sc.kinematics.jacobian(m, qm, link=4, point=T4[:3, :3].T @ (com - T4[:3, 3]))
    np.testing.assert_allclose(tau_c, J[:3].T @ F, atol=0.3)
    c.reset(qm)
    T0 = sc.kinematics.tcp_pose(m, qm)
    for _ in range(100):
        qc, info = c.step(qm, twin.flange_wrench(), twin.external_torques())
    assert info.in_contact and np.linalg.norm(info.qd_n) > 0.01
    T = sc.kinematics.tcp_pose(m, qc)
    assert np.linalg.norm(T[:3, 3] - T0[:3, 3]) < 1e-8  # the EEF stays where it is (eq. 4.31)
    assert np.linalg.norm(qc - qm) > 1e-3  # while the arm yields
    assert (qc - qm) @ (J[:3].T @ F) > 0.0  # in the direction the push drives it


def test_configuration_is_validated():
    with pytest.raises(ConfigurationError, match=r"ContactConfig\.gain must be a non-empty tuple of values >= 0"):
        ContactConfig(gain=(-1.0,))
    with pytest.raises(ConfigurationError, match=r"ContactConfig\.deadband must be finite"):
        ContactConfig(deadband=np.nan)
    with pytest.raises(ConfigurationError, match=r"ContactConfig.sensor_com_n must have shape \(3,\)"):
        ContactConfig(sensor_com_n=(0.0, 0.0))
    with pytest.raises(InputTypeError, match="guide must be a PreciseHandGuiding"):
        ContactHandGuiding("not a guide")
