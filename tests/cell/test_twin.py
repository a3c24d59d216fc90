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
