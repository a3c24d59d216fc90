"""The MuJoCo cell built from a RobotModel has the model's kinematics, dynamics, limits and capsules."""

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError, InputShapeError, InputTypeError, InputValueError
from safecobot.sim import Box, CellLayout, ToolLoad, capsule_fixtures_part, cell_mjcf, load_cell

ROBOTS = {
    "iiwa14": sc.robots.iiwa14("media_flange_electric"),
    "iiwa7": sc.robots.iiwa7(),
    "random9": sc.robots.random_chain(9, 4),
}


def _state(mj, d, q, qd):
    d.qpos[:] = q
    d.qvel[:] = qd
    mujoco.mj_forward(mj, d)
    M = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, d, M)
    return M, d.qfrc_bias.copy()


@pytest.mark.parametrize("name", list(ROBOTS))
def test_twin_mass_matrix_and_bias_equal_safecobot_dynamics(name, rng):
    m = ROBOTS[name]
    mj, d = load_cell(m, actuators=False)
    for _ in range(5):
        q, qd = rng.uniform(m.q_min, m.q_max), rng.normal(size=m.n)
        M, bias = _state(mj, d, q, qd)
        scale = np.abs(M).max()
        np.testing.assert_allclose(M, sc.dynamics.mass_matrix(m, q), atol=1e-12 * scale)
        tau = sc.dynamics.inverse_dynamics(m, q, qd, np.zeros(m.n))  # C qd + g
        np.testing.assert_allclose(bias, tau, atol=1e-11 * max(1.0, np.abs(tau).max()))


def test_tool_body_matches_a_payload_merged_into_the_last_link(rng):
    m = sc.robots.iiwa14(
        "media_flange_electric", tool=np.array([[0, -1, 0, 0.01], [1, 0, 0, 0.0], [0, 0, 1, 0.12], [0, 0, 0, 1.0]])
    )
    load = ToolLoad(1.5, (0.02, 0.0, 0.04), np.diag([2e-3, 3e-3, 1e-3]))
    mj, d = load_cell(m, tool=load, actuators=False)
    merged = m.with_payload(load.mass, load.com, load.inertia)
    q, qd = rng.uniform(m.q_min, m.q_max), rng.normal(size=7)
    M, bias = _state(mj, d, q, qd)
    np.testing.assert_allclose(M, sc.dynamics.mass_matrix(merged, q), atol=1e-12)
    np.testing.assert_allclose(bias, sc.dynamics.inverse_dynamics(merged, q, qd, np.zeros(7)), atol=1e-11)


def test_sites_and_capsule_geoms_follow_the_kinematics(rng):
    m = ROBOTS["iiwa14"]
    layout = CellLayout(base_pos=(0.1, -0.2, 0.9))
    mj, d = load_cell(m, layout)
    q = rng.uniform(m.q_min, m.q_max)
    d.qpos[:] = q
    mujoco.mj_forward(mj, d)
    base = np.array([0.1, -0.2, 0.9])
    T = sc.kinematics.link_frames(m, q)
    for i in range(m.n):
        np.testing.assert_allclose(d.site(f"frame{i + 1}").xpos, T[i, :3, 3] + base, atol=1e-12)
        np.testing.assert_allclose(d.site(f"frame{i + 1}").xmat.reshape(3, 3), T[i, :3, :3], atol=1e-12)
    tcp = sc.kinematics.tcp_pose(m, q)
    np.testing.assert_allclose(d.site("tcp").xpos, tcp[:3, 3] + base, atol=1e-12)
    np.testing.assert_allclose(d.site("tcp").xmat.reshape(3, 3), tcp[:3, :3], atol=1e-12)
    start, end, radius = sc.kinematics.capsule_endpoints(m, q)
    for k, c in enumerate(m.capsules):
        g = d.geom(f"robot_{c.name}")
        np.testing.assert_allclose(g.xpos, 0.5 * (start[k] + end[k]) + base, atol=1e-12)
        assert mj.geom(f"robot_{c.name}").size[0] == pytest.approx(radius[k])
        assert 2 * mj.geom(f"robot_{c.name}").size[1] == pytest.approx(np.linalg.norm(end[k] - start[k]))


def test_limits_servos_and_obstacles_come_from_the_model():
    m = ROBOTS["iiwa7"]
    mj, _ = load_cell(m, CellLayout(obstacles=(Box((0.8, 0.0, 1.2), (0.1, 0.2, 0.3), "shelf"),)))
    np.testing.assert_allclose(mj.jnt_range, np.column_stack([m.q_min, m.q_max]))
    np.testing.assert_allclose(mj.actuator_forcerange, np.column_stack([-m.tau_max, m.tau_max]))
    assert mj.opt.timestep == 0.001 and mj.nu == 7
    np.testing.assert_allclose(mj.geom("obstacle_shelf").size, [0.1, 0.2, 0.3])
    assert mj.nsensor == 7 + 3  # joint torques, flange force and torque, TCP accelerometer


def test_servos_hold_a_pose_and_the_flange_sensor_weighs_the_tool():
    m = sc.robots.iiwa14()
    mj, d = load_cell(m, tool=ToolLoad(2.0, (0.0, 0.0, 0.05), np.eye(3) * 1e-3))
    q = np.zeros(7)  # straight up: the flange z axis points up
    d.qpos[:] = q
    d.ctrl[:] = q
    for _ in range(500):
        mujoco.mj_step(mj, d)
    assert np.abs(d.qpos - q).max() < 1e-3
    force = d.sensor("flange_force").data
    assert force[2] == pytest.approx(2.0 * 9.81, rel=1e-2)  # the flange carries the tool's weight
    assert np.abs(d.sensordata[:7]).max() <= m.tau_max.max()


def test_bad_layout_is_refused():
    with pytest.raises(ConfigurationError, match="timestep and servo_kp must be > 0"):
        CellLayout(timestep=0.0)
    with pytest.raises(ConfigurationError, match="table_half must be 3 finite numbers > 0"):
        CellLayout(table_half=(0.6, 0.6))
    with pytest.raises(ConfigurationError, match="base_pos"):
        CellLayout(base_pos=(0.0, 0.0, float("nan")))
    with pytest.raises(ConfigurationError, match="servo_kp must be a number"):
        CellLayout(servo_kp="stiff")
    with pytest.raises(ConfigurationError, match="obstacles must be a tuple of Box"):
        CellLayout(obstacles=((0, 0, 0),))
    with pytest.raises(ConfigurationError, match=r"Box\.half"):
        Box((0.0, 0.0, 0.0), (0.1, -0.1, 0.1))
    with pytest.raises(InputTypeError, match="layout must be a CellLayout"):
        cell_mjcf(ROBOTS["iiwa14"], layout={"timestep": 0.001})
    with pytest.raises(ConfigurationError, match="tool mass must be a finite number >= 0 kg"):
        ToolLoad(-1.0)
    with pytest.raises(ConfigurationError, match=r"tool inertia must be a finite \(3, 3\) matrix"):
        ToolLoad(1.0, inertia=np.eye(2))


def test_bad_fixtures_are_refused():
    with pytest.raises(InputShapeError, match=r"capsules must have shape \(k, 7\)"):
        capsule_fixtures_part(np.zeros((2, 6)), (0.0, 0.0, 1.0))
    with pytest.raises(InputValueError, match="radii must be > 0 m"):
        capsule_fixtures_part(np.zeros((1, 7)), (0.0, 0.0, 1.0))
    part = capsule_fixtures_part([[0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.05]], (0.0, 0.0, 1.0))
    assert 'fromto="0 0 1 0.10000000000000001 0 1"' in part.worldbody and 'size="0.05"' in part.worldbody


def test_parts_are_inserted_into_the_cell():
    from safecobot.sim import MjcfPart

    part = MjcfPart(
        worldbody='<body name="probe" mocap="true" pos="1 0 1"><site name="probe"/></body>',
        sensors='<framepos name="probe_pos" objtype="site" objname="probe"/>',
    )
    mj, d = load_cell(ROBOTS["iiwa14"], parts=(part,))
    mujoco.mj_forward(mj, d)
    np.testing.assert_allclose(d.sensor("probe_pos").data, [1, 0, 1])
