"""TaskStateMachine (Alg. 3.4): the goal moves, pauses for the coworker, resumes, switches modes, completes."""

from __future__ import annotations

import numpy as np
import pytest

import safecobot as sc
from safecobot.control import AvoidanceConfig, AvoidanceController, Segment, TaskPath, TaskStateMachine
from safecobot.control.state_machine import COMPLETED, MOVING, PAUSED, REACHING
from safecobot.errors import ConfigurationError, InputTypeError, InputValueError

M = sc.robots.iiwa14()
HOME = sc.robots.HOME
P0 = sc.kinematics.tcp_pose(M, HOME)[:3, 3]
DT = 0.001


def line(*flags, length=0.1, speed=0.1):
    pts = [P0 + [0.0, i * length, 0.0] for i in range(len(flags) + 1)]
    return TaskPath.from_points(pts, avoidance=list(flags), speed=speed)


def test_goal_moves_at_the_segment_speed():
    sm = TaskStateMachine(TaskPath.from_points([P0, P0 + [0, 0.2, 0]], speeds=[0.05]))
    for _ in range(1000):
        st = sm.step(DT, in_zone=False)
    np.testing.assert_allclose(st.goal, P0 + [0, 0.05, 0], atol=1e-12)
    assert st.phase == MOVING and st.progress == pytest.approx(0.25) and not st.completed


def test_goal_stops_while_someone_is_in_the_zone_and_resumes_after():
    sm = TaskStateMachine(line(True, length=0.3))
    for _ in range(500):
        sm.step(DT, in_zone=False)
    stopped_at = sm.goal
    for _ in range(700):
        st = sm.step(DT, in_zone=True)
        assert st.phase == PAUSED and st.human_in_zone
        np.testing.assert_array_equal(st.goal, stopped_at)
    for _ in range(500):
        st = sm.step(DT, in_zone=False)
    assert st.phase == MOVING
    np.testing.assert_allclose(st.goal, P0 + [0, 0.1, 0], atol=1e-12)  # 1 s of motion in all


def test_inactive_segment_keeps_working_unless_told_to_pause():
    for pause, moved in ((False, True), (True, False)):
        sm = TaskStateMachine(line(False, length=0.3), pause_inactive=pause)
        g0 = sm.goal
        st = [sm.step(DT, in_zone=True) for _ in range(100)][-1]
        assert bool(np.linalg.norm(st.goal - g0) > 0.009) == moved and st.avoidance_active is False


def test_segment_end_waits_for_the_tcp_then_switches_mode():
    sm = TaskStateMachine(line(True, False), reach_tolerance=0.005)
    for _ in range(1500):
        st = sm.step(DT, in_zone=False, tcp=P0)  # the TCP lags far behind
    assert st.phase == REACHING and st.segment == 0
    np.testing.assert_allclose(st.goal, P0 + [0, 0.1, 0])
    st = sm.step(DT, in_zone=False, tcp=P0 + [0, 0.097, 0])  # within 5 mm
    assert st.segment == 1 and st.switched and st.avoidance_active is False and st.phase == MOVING
    assert not sm.step(DT, in_zone=False).switched


def test_safety_distance_overrides_the_zone_test():
    ctrl = AvoidanceController(M)
    H = np.array([[P0[0] - 0.2, 0.45, P0[2], P0[0] + 0.2, 0.45, P0[2], 0.05]])  # d_min about 0.33 m
    _, info = ctrl.step(HOME, np.zeros(7), P0, H)
    assert not info.in_safety_zone
    for dist, paused in ((None, False), (0.5, True)):
        sm = TaskStateMachine(line(True), safety_distance=dist)
        assert (sm.step(DT, info).phase == PAUSED) is paused


def test_validation():
    with pytest.raises(InputTypeError, match="path must be a TaskPath"):
        TaskStateMachine([Segment([0, 0, 0], [1, 0, 0])])
    with pytest.raises(ConfigurationError, match=r"safety_distance \[m\] must be > 0"):
        TaskStateMachine(line(True), safety_distance=-1)
    with pytest.raises(ConfigurationError, match=r"reach_tolerance \[m\] must be finite"):
        TaskStateMachine(line(True), reach_tolerance=np.nan)
    sm = TaskStateMachine(line(True))
    with pytest.raises(InputValueError, match="dt must be > 0 s"):
        sm.step(0.0, in_zone=False)
    with pytest.raises(InputValueError, match="needs info"):
        sm.step(DT)
    with pytest.raises(InputValueError, match="not both"):
        sm.step(DT, sm, in_zone=False)


def run_task(path, human=None, seconds=12.0, cfg=AvoidanceConfig()):
    """Controller + state machine on the iiwa 14, q += qd dt; human(t) -> (table, velocities) or None."""
    ctrl = AvoidanceController(M, cfg)
    sm = TaskStateMachine(path)
    q, qd = HOME.copy(), np.zeros(7)
    log = []
    for k in range(int(seconds / cfg.dt)):
        H, V = (np.zeros((0, 7)), None) if human is None else human(k * cfg.dt)
        qd, info = ctrl.step(q, qd, sm.goal, H, V, active=sm.avoidance_active)
        st = sm.step(cfg.dt, info)
        log.append((qd.copy(), info.d_min, st.phase, st.segment, info.eef, st.goal, info.gamma))
        q = q + qd * cfg.dt
        if st.completed:
            break
    return sm, log


def test_straight_line_task_completes_without_a_human():
    path = TaskPath.from_points([P0, P0 + [0.0, 0.3, 0.0]], speed=0.1)
    sm, log = run_task(path)
    assert sm.completed and sm.progress == 1.0 and log[-1][2] == COMPLETED
    t_done = len(log) * DT
    assert 3.0 < t_done < 4.5  # 3 s of goal motion plus the final approach
    tcp = np.array([r[4] for r in log])
    assert np.abs(tcp[:, [0, 2]] - P0[[0, 2]]).max() < 0.01  # the TCP stays on the line
    np.testing.assert_allclose(tcp[-1], path.end, atol=0.005)


def test_assembly_like_task_pauses_for_the_coworker_and_stays_continuous():
    """Alg. 3.4 / Fig. 3.22: avoidance on, off (clip insertion), on; the coworker comes close during
    the first segment and again around the switches."""
    path = TaskPath.from_points(
        [P0, P0 + [0, 0.15, 0], P0 + [0, 0.25, 0], P0 + [0, 0.4, 0]],
        avoidance=[True, False, True],
        speeds=[0.1, 0.05, 0.1],
    )

    def offset(t):
        """x of the coworker's forearm in front of the robot: 1 m away, 0.25 m during two visits (0.5 s ramps)."""
        x = 1.0
        for t0, t1 in ((0.3, 2.6), (4.6, 6.5)):
            x = min(x, np.interp(t, [t0, t0 + 0.5, t1, t1 + 0.5], [1.0, 0.25, 0.25, 1.0], left=1.0, right=1.0))
        return x

    def human(t):
        x, z = P0[0] + offset(t), P0[2] + 0.12
        vx = (offset(t + 1e-4) - offset(t)) / 1e-4
        V = np.zeros((1, 2, 3))
        V[0, :, 0] = vx
        return np.array([[x, P0[1] - 0.3, z, x, P0[1] + 0.6, z, 0.04]]), V

    sm, log = run_task(path, human, seconds=20.0)
    assert sm.completed
    phases = [r[2] for r in log]
    paused = [k for k, p in enumerate(phases) if p == PAUSED]
    assert paused and 0.3 <= paused[0] * DT < 0.8 and paused[-1] * DT < 3.1  # paused while the coworker was near
    goals = np.array([r[5] for r in log])
    paused_set = set(paused)
    for k in paused:  # the goal does not move while paused
        if k - 1 in paused_set:
            np.testing.assert_array_equal(goals[k], goals[k - 1])
    assert not [k for k in paused if 3.2 < k * DT < 4.6]  # nobody near: no pause
    assert min(r[1] for r in log) > AvoidanceConfig().d_cr
    cmds = np.array([r[0] for r in log])
    jumps = np.abs(np.diff(cmds, axis=0)).max(axis=1)
    switches = [k for k in range(1, len(log)) if log[k][3] != log[k - 1][3]]
    assert len(switches) == 2
    for k in switches:  # no jump at the mode switches beyond the ordinary cycle-to-cycle change
        assert jumps[k - 1 : k + 50].max() < 0.01
