"""The compiled kernels of hand-guiding against their plain-numpy counterparts."""

import numpy as np
from scipy.spatial.transform import Rotation

import safecobot as sc
from safecobot.control.handguide import (
    ContactConfig,
    ContactHandGuiding,
    HandGuidingTool,
    PreciseHandGuiding,
    hand_wrench,
    joint_limit_factors,
    moment_commands,
    null_space_velocity,
)
from safecobot.control.handguide import _kernels as K

TOOL_T = np.eye(4)
TOOL_T[:3, :3] = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_matrix()
TOOL_T[:3, 3] = (0.02, 0.01, 0.11)


def _model():
    return sc.robots.iiwa14("media_flange_electric", tool=TOOL_T)


def test_hand_wrench_kernel_matches_numpy(rng):
    m = _model()
    tool = HandGuidingTool.at_flange(m, 1.3, (0.01, -0.02, -0.04))
    out = np.empty((5, 3))
    for _ in range(10):
        u = rng.normal(0, 10, 6)
        R = Rotation.random(random_state=int(rng.integers(1000))).as_matrix()
        K.hand_wrench_kernel(u, R, tool.R_e_s, tool.p_e_s, tool.com_s, tool.mass * tool.gravity, out)
        f_e, f_b, m_e = hand_wrench(u, R, tool)
        m_xy, m_z = moment_commands(m_e, R)
        np.testing.assert_allclose(out, np.array([f_e, f_b, m_e, m_xy, m_z]), atol=1e-12)


def test_pose_kernels_match_kinematics(rng):
    T_ref = np.eye(4)
    T_ref[:3, :3] = Rotation.random(random_state=2).as_matrix()
    T_ref[:3, 3] = (0.3, -0.1, 0.5)
    xdot = np.array([0.1, -0.05, 0.02, 0.3, -0.2, 0.5])
    T = np.empty((4, 4))
    K.goal_pose(T_ref, xdot, 0.7, 0.01, T)
    np.testing.assert_allclose(T[:3, 3], T_ref[:3, 3] + 0.007 * xdot[:3], atol=1e-15)
    np.testing.assert_allclose(
        T[:3, :3], Rotation.from_rotvec(0.007 * xdot[3:]).as_matrix() @ T_ref[:3, :3], atol=1e-14
    )
    e = np.empty(6)
    for ang in (1e-9, 0.3, 2.0, np.pi - 1e-6):
        Tg = T_ref.copy()
        rv = ang * np.array([0.6, -0.0, 0.8])
        Tg[:3, :3] = Rotation.from_rotvec(rv).as_matrix() @ T_ref[:3, :3]
        K.pose_error_kernel(Tg, T_ref, e)
        np.testing.assert_allclose(e, sc.kinematics.pose_error(Tg, T_ref), atol=1e-9)
        np.testing.assert_allclose(e[3:], rv, atol=1e-6)


def test_limit_factor_kernel_matches_numpy(rng):
    m = _model()
    lo, hi = np.asarray(m.q_min, float), np.asarray(m.q_max, float)
    out = np.empty(7)
    for _ in range(20):
        q, qd = rng.uniform(lo - 0.1, hi + 0.1), rng.normal(size=7)
        prod = K.limit_factors_kernel(q, qd, lo, hi, 0.2, out)
        ref = joint_limit_factors(q, qd, lo, hi, 0.2)
        np.testing.assert_allclose(out, ref, atol=1e-15)
        assert prod == np.prod(ref)


def test_contact_kernel_matches_numpy(rng):
    m = _model()
    tool = HandGuidingTool.at_flange(m, 1.3, (0.01, -0.02, -0.04))
    cfg = ContactConfig(
        deadband=0.0,
        qd_n_max=100.0,
        filter_time=0.0,
        sensor_mass=0.4,
        sensor_com_n=(0.0, 0.0, 0.14),
        modeled_payload_mass=1.3,
        modeled_payload_com_tcp=(0.01, -0.02, -0.04),
    )
    c = ContactHandGuiding(PreciseHandGuiding(m, tool), cfg)
    for _ in range(5):
        q = rng.uniform(m.q_min * 0.5, m.q_max * 0.5)
        w, tau = rng.normal(0, 5, 6), rng.normal(0, 5, 7)
        c.reset(q)
        _, info = c.step(q, w, tau)
        tau_c, tau_fs = c.contact_torques(q, w, tau)
        np.testing.assert_allclose(info.tau_c, tau_c, atol=1e-10)
        np.testing.assert_allclose(info.tau_fs, tau_fs, atol=1e-10)
        np.testing.assert_allclose(info.qd_n, null_space_velocity(m, q, tau_c, 0.08), atol=1e-9)
