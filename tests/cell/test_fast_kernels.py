"""The compiled chunk of the cell loop against the Python objects it stands for, bit for bit.

Reference: per cycle ``AvoidanceController.step`` on the twin's joints, ``TaskStateMachine.step``,
``TwinRobot.command_joint_velocities`` and ``TwinRobot.step()``. The chunk kernel runs the same
cycles in chunks (ten cycles, cut short where a 15 Hz sample falls due) with a perceived coworker
that changes between chunks; commands, records, twin state, controller and task state must be
equal to the last bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

import safecobot as sc
from safecobot._kernel_call import Kernel
from safecobot.cell import _fast_kernels as FK
from safecobot.control import AvoidanceController, TaskPath, TaskStateMachine
from safecobot.sim import CellLayout, Coworker, Stand, TwinRobot, Walk
from safecobot.sim._sensor_math import SampleClock

MODEL = sc.robots.iiwa14("media_flange_electric")
P0 = sc.kinematics.tcp_pose(MODEL, sc.robots.HOME)[:3, 3]
CYCLES = 1500


def cell():
    """Twin with a walking coworker, the thesis controller and a two-segment task from the home pose."""
    cw = Coworker(script=(Stand(0.3), Walk(((1.1, 0.3),), speed=1.0), Stand(5.0)), seed=1, start=(2.0, 0.8, math.pi))
    twin = TwinRobot(MODEL, CellLayout(), coworker=cw, q0=sc.robots.HOME)
    ctrl = AvoidanceController(MODEL)
    path = TaskPath.from_points([P0, P0 + [0.0, 0.15, -0.05], P0 + [0.05, 0.2, -0.05]], avoidance=[True, False])
    return twin, ctrl, TaskStateMachine(path, reach_tolerance=0.02)


def human(k):
    """The perceived coworker at cycle k: a forearm that comes within reach of the robot and leaves."""
    x = P0[0] + 0.25 + 0.6 * abs(math.cos(k * 0.002))
    table = np.array([[x, P0[1] - 0.3, P0[2], x, P0[1] + 0.3, P0[2] + 0.05, 0.05]])
    vel = np.zeros((1, 2, 3))
    vel[0, :, 0] = -1.2 * math.sin(k * 0.002)
    return table, vel


def reference(twin, ctrl, sm, cycles, ready_from=30):
    n, dt = MODEL.n, twin.period
    cmd, rows = np.zeros(n), []
    for k in range(cycles):
        table, vel = human(k - k % 10)
        q, qd = twin.joint_positions(), twin.joint_velocities()
        if k >= ready_from:
            cmd, info = ctrl.step(q, qd, sm.goal, table, vel, active=sm.avoidance_active, out=cmd)
            sm.step(dt, info)
        else:
            cmd[:] = 0.0
        twin.command_joint_velocities(cmd)
        twin.step()
        rows.append(np.concatenate([cmd, twin.joint_positions(), twin.joint_velocities()]))
    return np.array(rows)


def compiled(twin, ctrl, sm, cycles, ready_from=30, qd_max=None):
    n, dt = MODEL.n, twin.period
    cmd = np.zeros(n)
    rec = np.full((cycles, FK.record_columns(n)), -1.0)
    status = np.zeros(3, dtype=np.int64)
    twin.command_joint_velocities(cmd)
    tw = twin.compiled_cycle_args()
    P, tcp, caps, block, info = ctrl.kernel_arrays()
    path, params, state, goal = sm.kernel_arrays()
    hold, qd_max = np.zeros(3), MODEL.qd_max if qd_max is None else qd_max
    clock = SampleClock(15.0)
    entry = None
    k = 0
    while k < cycles:
        t = twin.time()
        if clock.is_due(t):
            clock.advance(t)
        table, vel = human(k - k % 10)
        args = (min(10 - k % 10, cycles - k), clock.next_time, dt, t, k >= ready_from, P, tcp, caps, block, info)
        args += (table, vel, True, path, params, state, goal, hold, True, cmd, qd_max, tw, rec, k, status)
        if entry is None:
            entry = Kernel(FK.run_chunk, *[numba.typeof(a) for a in args]).compile()
        done = entry(*args)
        if status[0]:
            return rec[: k + done], status, cmd
        assert done >= 1
        k += done
    return rec, status, cmd


def test_chunks_equal_the_python_objects_cycle_by_cycle():
    a, b = cell(), cell()
    want = reference(*a, CYCLES)
    rec, status, _ = compiled(*b, CYCLES)
    assert status[0] == 0
    n = MODEL.n
    np.testing.assert_array_equal(rec[:, FK.R_QD :], want)
    dt = a[0].period
    t = np.cumsum(np.r_[0.0, np.full(CYCLES - 1, dt)])  # MuJoCo's float sums of the time
    np.testing.assert_array_equal(rec[:, FK.R_T], t)
    assert (rec[:30, FK.R_READY] == 0).all() and (rec[30:, FK.R_READY] == 1).all()
    assert np.isnan(rec[:30, FK.R_CYCLE + 1]).all() and np.isfinite(rec[30:, FK.R_CYCLE + 1]).all()
    (ta, ca, sa), (tb, cb, sb) = a, b
    for x, y in ((ta.data.qpos, tb.data.qpos), (ta.data.qvel, tb.data.qvel), (ta.data.mocap_pos, tb.data.mocap_pos)):
        np.testing.assert_array_equal(x, y)
    assert ta.time() == tb.time()
    np.testing.assert_array_equal(ca.kernel_arrays()[3], cb.kernel_arrays()[3])  # controller state and info
    np.testing.assert_array_equal(sa.kernel_arrays()[2], sb.kernel_arrays()[2])  # task state
    np.testing.assert_array_equal(ta.target, tb.target)
    # the coworker came into the zone (the goal paused) and the task moved on
    assert (rec[:, FK.R_CYCLE + 2].any() and sb.segment == 1) or sb.progress > 0.2
    assert np.abs(rec[:, FK.R_QD : FK.R_QD + n]).max() > 0.01


def test_a_refused_command_stops_the_chunk_before_that_cycle():
    """A command above the speed limits (as command_joint_velocities would refuse it) stops the chunk
    with the twin untouched by that cycle; the caller repeats the Python call to raise the typed error."""
    twin, ctrl, sm = cell()
    limit = np.full(MODEL.n, 1e-3)  # far below what the controller commands
    rec, status, cmd = compiled(twin, ctrl, sm, 200, ready_from=10, qd_max=limit)
    c = int(status[1])
    assert status[0] == FK.SPEED and 0 <= c < 10 and len(rec) == 10 + c
    assert twin.time() == pytest.approx((10 + c) * twin.period, abs=1e-12)  # the refused cycle did not run
    applied = twin.compiled_cycle_args()[4]
    np.testing.assert_array_equal(applied, rec[-1, FK.R_QD : FK.R_QD + MODEL.n])  # nor was its command applied
    j = int(status[2])
    assert abs(cmd[j]) > 1e-3 >= abs(applied[j])  # the loop's buffer holds the refused command
