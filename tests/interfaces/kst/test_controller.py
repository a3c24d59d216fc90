"""SunriseController on the twin, stepped as fast as possible (realtime=False): modes and limits."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from kst_helpers import make_twin

from safecobot import robots
from safecobot.errors import ConfigurationError, InputTypeError, JointLimitError
from safecobot.interfaces.kst import Mode, SunriseController
from safecobot.interfaces.kst.controller import LIMITER_CAP, LIMITER_WIDTH, MotionResult
from safecobot.interfaces.kst.motion import plan_joint_ptp

pytestmark = pytest.mark.sockets  # a controller thread in one test; the others step it by hand

Q = robots.HOME


def test_servo_joints_follows_the_lts_limiter_and_the_speed_limits():
    twin = make_twin()
    ctl = SunriseController(twin, realtime=False)
    ctl.enter(Mode.SERVO_JOINTS)
    target = Q + np.array([0.5, 0, 0, 0, 0, 0, 0.001])
    ctl.set_joint_target(target)
    for _ in range(3):
        ctl._cycle_once()
    cmd = [ctl._cmd.copy()]
    for _ in range(10):
        ctl._cycle_once()
        cmd.append(ctl._cmd.copy())
    steps = np.diff(np.array(cmd), axis=0)
    np.testing.assert_allclose(steps[:, 0], twin.model.qd_max[0] * twin.period)  # capped by the speed limit
    dj = target[6] - cmd[0][6]
    expected = LIMITER_CAP * (1 - np.exp(-((dj / LIMITER_WIDTH) ** 2)))
    assert steps[0, 6] == pytest.approx(expected, rel=1e-9)  # small errors are attenuated
    assert steps[0, 6] < 0.05 * dj
    with pytest.raises(JointLimitError):
        ctl.set_joint_target(np.full(7, 3.0))
    with pytest.raises(JointLimitError):
        ctl.set_joint_velocity(np.full(7, 9.0))


def test_ptp_runs_and_reports_done():
    twin = make_twin()
    ctl = SunriseController(twin, realtime=False)
    ctl.start()
    try:
        res, _ = ctl.run(plan_joint_ptp(twin.model, Q, Q + 0.1, 1.0))
    finally:
        ctl.stop()
    assert res is MotionResult.DONE
    np.testing.assert_allclose(twin.joint_positions(), Q + 0.1, atol=np.radians(0.1))


def test_velocity_mode_stops_a_joint_at_its_limit():
    q0 = Q.copy()
    q0[0] = robots.iiwa14().q_max[0] - 0.01
    twin = make_twin(q0)
    ctl = SunriseController(twin, realtime=False)
    ctl.enter(Mode.VELOCITY)
    ctl.set_joint_velocity([1.0, 0, 0, 0, 0, 0, 0])
    for _ in range(100):
        ctl._cycle_once()
    assert ctl._cmd[0] <= twin.model.q_max[0]
    assert ctl.joint_velocity[0] == 0.0


def test_leave_mode_and_bad_arguments():
    twin = make_twin()
    ctl = SunriseController(twin, realtime=False)
    assert ctl.leave_mode() is False
    ctl.enter(Mode.IMPEDANCE)
    ended = threading.Event()
    threading.Thread(target=lambda: (ctl.wait_mode_end(threading.Event()), ended.set()), daemon=True).start()
    assert ctl.leave_mode() is True
    assert ended.wait(1.0)
    with pytest.raises(ConfigurationError, match="limiter must be 'lts' or 'none'"):
        SunriseController(twin, limiter="soft")
    with pytest.raises(InputTypeError, match="must implement the Robot protocol"):
        SunriseController(object())
