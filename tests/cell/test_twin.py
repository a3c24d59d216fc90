"""The twin cell: sensors sampled at their rates as loop sources, the scanner where the spec mounts it."""

import dataclasses
import math

import numpy as np
import pytest

from safecobot import kinematics
from safecobot.cell import ScannerSpec
from safecobot.cell.twin import (
    TwinImuSource,
    TwinScanSource,
    build_twin_world,
    scanner_config,
    scanner_in_base,
    start_configuration,
    task_start,
)

from .conftest import line_cell


def test_sources_deliver_at_their_rates_on_the_twin_clock(cell_spec):
    world = build_twin_world(cell_spec, seed=0)
    twin = world.twin
    scans = TwinScanSource(world.scanner, twin, 0.2)
    imus = TwinImuSource(world.imus, twin, 0.05)
    got_scans, got_imus = [], []
    for _ in range(1000):
        t = twin.time()
        s, m = scans.poll(t), imus.poll(t)
        if s is not None:
            got_scans.append(s)
        if m is not None:
            got_imus.append(m)
        twin.step()
    assert len(got_scans) == 15 and len(got_imus) == 100  # one second: 15 Hz and 100 Hz
    assert scans.latest() is got_scans[-1] and got_scans[0].ranges.shape == scans.angles.shape
    assert got_imus[0].quat_wxyz.shape == (5, 4) and imus.names[0] == "chest"
    assert all(s.received == s.time for s in got_scans)  # the twin's scans have no transport delay


def test_the_scanner_sits_at_the_mounting_of_the_spec():
    spec = dataclasses.replace(line_cell(), scanner=ScannerSpec(mounting=(0.7, -0.7, -0.7, -math.pi / 4)))
    cfg = scanner_config(spec)
    base = spec.twin.layout.robot_base()
    assert np.allclose(np.array(cfg.position) - base, (0.7, -0.7, -0.7)) and cfg.yaw == -math.pi / 4
    assert scanner_in_base(spec, cfg) == (0.7, -0.7, -math.pi / 4)
    default = scanner_config(line_cell())
    assert scanner_in_base(line_cell(), default)[:2] == pytest.approx(
        (default.position[0] - base[0], default.position[1] - base[1])
    )


def test_the_robot_starts_with_its_tcp_at_the_task_start(cell_spec):
    world = build_twin_world(cell_spec)
    q0 = start_configuration(world.model, task_start(cell_spec))
    assert np.allclose(kinematics.tcp_pose(world.model, q0)[:3, 3], cell_spec.task.path.start, atol=1e-6)
    assert np.allclose(world.twin.joint_positions(), q0)


def test_the_point_speed_bound_covers_every_capsule_point():
    """Sampled points on the capsules' axes, moved by a small joint step: none is faster than the
    bound; the bound is sum |qd_i| times a distance from a joint axis, at most the arm's 1.3 m reach."""
    from safecobot.cell.spec import robot_model
    from safecobot.cell.twin import MOVING_POINT_SPEED, point_speed_bound

    model = robot_model(line_cell().robot)
    rng = np.random.default_rng(3)
    q = 0.5 * (model.q_min + model.q_max) + rng.uniform(-0.5, 0.5, model.n)
    qd = rng.uniform(-1.0, 1.0, model.n)
    bound = point_speed_bound(model, q, qd)
    h = 1e-6
    a, b = kinematics.capsule_table(model, q), kinematics.capsule_table(model, q + h * qd)
    fastest_end = 0.0
    for i in range(a.shape[0]):
        ra, rb = a[i, 6], b[i, 6]
        assert ra == rb
        for s in np.linspace(0.0, 1.0, 5):
            pa = a[i, :3] + s * (a[i, 3:6] - a[i, :3])
            pb = b[i, :3] + s * (b[i, 3:6] - b[i, :3])
            fastest_end = max(fastest_end, np.linalg.norm(pb - pa) / h)
    assert fastest_end <= bound + 1e-6
    omega = np.sum(np.abs(qd))
    assert bound <= 1.5 * omega
    assert point_speed_bound(model, q, np.zeros(model.n)) == 0.0
    assert point_speed_bound(model, q, np.full(model.n, 1e-4)) < MOVING_POINT_SPEED


def test_the_true_human_speed_towards_the_robot_follows_the_distance_rate():
    """The coworker walks up to a still robot at 0.8 m/s: its true closing speed at the closest pair
    equals minus the rate of the true distance (while the pair stays), and never jumps."""
    from safecobot.cell.twin import WorldTruth
    from safecobot.sim import Stand, Walk

    spec = line_cell(script=(Stand(0.3), Walk(((0.75, 0.0),), speed=0.8), Stand(5.0)))
    world = build_twin_world(spec, seed=0)
    truth = WorldTruth(world)
    for _ in range(80):
        world.twin.step(10)
        truth.observe()
    c = truth.cols
    t, d, v = np.array(c["t"]), np.array(c["d_true"]), np.array(c["v_h_true"])
    rate = -np.gradient(d, t)
    walking = (t > 0.45) & (t < 0.55)
    assert np.all(np.abs(v[t < 0.25]) < 0.01)  # standing (a slight sway)
    assert np.median(v[walking]) == pytest.approx(np.median(rate[walking]), abs=0.05)
    assert 0.3 < np.median(v[walking]) < 1.2 and np.max(np.abs(v)) < 2.0
    assert not any(c["moving"])  # the robot stood still throughout
