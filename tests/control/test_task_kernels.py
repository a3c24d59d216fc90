"""The compiled step of Alg. 3.4 against a plain-Python statement of the algorithm, bit for bit.

The reference below is the state machine as first written in Python (segment objects, properties,
``min``/``max`` on floats); the compiled kernels must give the same goals, phases and progress to
the last bit on random paths under random zone and TCP sequences, through every entry (zone and
TCP given, or an avoidance controller's info block).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import safecobot as sc
from safecobot.control import AvoidanceController, TaskPath, TaskStateMachine
from safecobot.control import _task_kernels as TK
from safecobot.control.state_machine import COMPLETED, MOVING, PAUSED, REACHING

M = sc.robots.iiwa14()


class ReferenceTask:
    """Alg. 3.4 in plain Python over a TaskPath (the oracle)."""

    def __init__(self, path, safety_distance=None, reach_tolerance=0.005, pause_inactive=False):
        self.path, self.sd, self.tol, self.pause = path, safety_distance, reach_tolerance, pause_inactive
        self.lengths = [s.length for s in path.segments]
        self.before = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.segment, self.arc, self.completed, self.phase, self.switched = 0, 0.0, False, MOVING, False

    @property
    def goal(self):
        if self.completed:
            return self.path.end
        return self.path.segments[self.segment].point_at(self.arc)

    @property
    def progress(self):
        return 1.0 if self.completed else float((self.before[self.segment] + self.arc) / self.path.length)

    def step(self, dt, zone, tcp):
        self.switched = False
        if self.completed:
            self.phase = COMPLETED
            return
        seg, length = self.path.segments[self.segment], self.lengths[self.segment]
        hold = zone and (seg.avoidance or self.pause)
        if self.arc < length:
            if hold:
                self.phase = PAUSED
            else:
                self.arc = min(self.arc + self.path.speed_of(self.segment) * dt, length)
                self.phase = MOVING
        if self.arc >= length:
            self.phase = REACHING
            d = None if tcp is None else math.sqrt(sum((float(a) - float(b)) ** 2 for a, b in zip(tcp, seg.end)))
            if d is None or d <= self.tol:
                was = seg.avoidance
                if self.segment + 1 >= len(self.path):
                    self.completed, self.phase, self.arc = True, COMPLETED, self.lengths[-1]
                    return
                self.segment, self.arc, self.phase = self.segment + 1, 0.0, MOVING
                self.switched = self.path.segments[self.segment].avoidance != was


def random_path(rng):
    m = int(rng.integers(1, 5))
    pts = np.cumsum(rng.uniform(-0.2, 0.2, (m + 1, 3)), axis=0) + [0.5, 0.0, 0.5]
    speeds = [None if rng.random() < 0.3 else float(rng.uniform(0.02, 0.3)) for _ in range(m)]
    return TaskPath.from_points(pts, speeds=speeds, avoidance=list(rng.random(m) < 0.6), speed=0.1)


def agree(sm, ref):
    np.testing.assert_array_equal(sm.goal, ref.goal)
    assert (sm.segment, sm.arc, sm.phase, sm.completed) == (ref.segment, ref.arc, ref.phase, ref.completed)
    assert sm.progress == ref.progress
    st = sm.status()
    assert st.switched == ref.switched and st.segment == ref.segment and st.progress == ref.progress


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_step_equals_the_reference_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    path = random_path(rng)
    pause = bool(seed % 2)
    sm = TaskStateMachine(path, reach_tolerance=0.01, pause_inactive=pause)
    ref = ReferenceTask(path, reach_tolerance=0.01, pause_inactive=pause)
    dt = 0.001 * (1 + seed % 3)
    zone = False
    for k in range(12000):
        if rng.random() < 0.002:
            zone = not zone
        if k % 3 == 0:
            tcp = None
        else:  # a TCP near the goal: sometimes within the tolerance of the segment end, sometimes not
            tcp = ref.goal + rng.normal(0.0, 0.008, 3)
        sm.step(dt, in_zone=zone, tcp=tcp)
        ref.step(dt, zone, tcp)
        agree(sm, ref)
        if ref.completed and rng.random() < 0.01:
            break
    assert sm.segment > 0 or len(path) == 1


def test_the_info_block_entry_equals_zone_and_tcp_given():
    """What a compiled loop calls (task_step_info_kernel on AvoidanceInfo's buffer) against step(in_zone=, tcp=)."""
    home = sc.robots.HOME
    p0 = sc.kinematics.tcp_pose(M, home)[:3, 3]
    path = TaskPath.from_points([p0, p0 + [0, 0.1, 0], p0 + [0, 0.15, 0]], avoidance=[True, False], speed=0.2)
    ctrl = AvoidanceController(M)
    for sd in (None, 0.5):
        a = TaskStateMachine(path, safety_distance=sd, reach_tolerance=0.003)
        b = TaskStateMachine(path, safety_distance=sd, reach_tolerance=0.003)
        q, qd = home.copy(), np.zeros(7)
        for k in range(3000):
            y = 0.45 if (k // 400) % 2 else 0.9  # a capsule that comes and goes
            H = np.array([[p0[0] - 0.2, y, p0[2], p0[0] + 0.2, y, p0[2], 0.05]])
            qd, info = ctrl.step(q, qd, a.goal, H, active=a.avoidance_active)
            sa = a.step(0.001, info)
            zone = info.in_safety_zone if sd is None else info.d_min < sd
            sb = b.step(0.001, in_zone=zone, tcp=info.eef)
            np.testing.assert_array_equal(sa.goal, sb.goal)
            assert (sa.phase, sa.segment, sa.switched, sa.human_in_zone) == (sb.phase, sb.segment, sb.switched, zone)
            q = q + qd * 0.001
        assert a.completed and b.completed
        np.testing.assert_array_equal(a.kernel_arrays()[2], b.kernel_arrays()[2])


def test_kernel_arrays_are_the_state():
    path = TaskPath.from_points([[0.5, 0, 0.5], [0.5, 0.1, 0.5]], speed=0.1)
    sm = TaskStateMachine(path)
    table, params, state, goal = sm.kernel_arrays()
    assert table.shape == (1, TK.PATH_COLS) and params.shape == (TK.PARAM_LEN,) and state.shape == (TK.STATE_LEN,)
    np.testing.assert_array_equal(table[0, TK.P_DIR : TK.P_DIR + 3], path[0].direction)
    assert table[0, TK.P_LEN] == path[0].length and params[TK.C_TOTAL] == path.length
    for _ in range(10):
        sm.step(0.01, in_zone=False)
    assert state[TK.S_ARC] == sm.arc and sm.arc == pytest.approx(0.01)
    np.testing.assert_array_equal(goal, sm.goal)
    sm.reset()
    assert state[TK.S_ARC] == 0.0 and sm.phase == MOVING
    np.testing.assert_array_equal(goal, path.start)
