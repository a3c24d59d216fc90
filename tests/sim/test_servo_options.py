"""The twin servo's options: integral action with anti-windup and velocity feed-forward (CellLayout)."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputTypeError, ModelError
from safecobot.sim import CellLayout, Coworker, ToolLoad, TwinRobot, Walk, cell_mjcf

PID = dict(servo_kv=250.0, servo_ki=60000.0)           # the hand-guiding cell's gains (T_i = 67 ms)


def _pushed(layout, force=(0.0, 30.0, -20.0), seconds=3.0):
    """Hold HOME, push the flange with a constant force; returns (twin, q error trace, torque trace)."""
    m = sc.robots.iiwa14()
    twin = TwinRobot(m, layout, q0=sc.robots.HOME)
    twin.command_joint_positions(sc.robots.HOME)
    twin.step(300)
    twin.data.xfrc_applied[twin.mj.body("tool").id, :3] = force
    err, tau = [], []
    for _ in range(int(seconds * 1000)):
        twin.step()
        err.append(sc.robots.HOME - twin.joint_positions())
        tau.append(twin.measured_torques())
    return twin, np.array(err), np.array(tau)


def test_integral_action_rejects_a_steady_external_force():
    pd, e_pd, _ = _pushed(CellLayout(servo_kv=250.0))
    pid, e_pid, tau = _pushed(CellLayout(**PID))
    ext = pd.external_torques()
    # the PD yields by tau_ext / kp; the PID comes back to the target
    np.testing.assert_allclose(e_pd[-1], -ext / pd.layout.servo_kp, atol=2e-5)
    assert np.abs(e_pd[-1]).max() > 1e-3
    assert np.abs(e_pid[-1]).max() < 1e-3 * np.abs(e_pd[-1]).max()
    # the integral carries the external torque; well damped: no oscillation left in the last second
    np.testing.assert_allclose(pid.servo_integral_torque(), -pid.external_torques(), atol=0.05)
    assert np.ptp(tau[-1000:], axis=0).max() < 0.05
    assert np.ptp(e_pid[-1000:], axis=0).max() < 1e-4


def test_velocity_feedforward_removes_the_lag_on_a_ramp():
    m = sc.robots.iiwa14()
    v = np.array([0.2, -0.15, 0.2, 0.25, -0.3, 0.3, 0.4])      # rad/s
    lag = {}
    for ff in (False, True):
        twin = TwinRobot(m, CellLayout(servo_velocity_feedforward=ff), q0=sc.robots.HOME)
        for k in range(1, 801):
            twin.command_joint_positions(sc.robots.HOME + v * k * 1e-3)
            twin.step()
        lag[ff] = twin.target - twin.joint_positions()
    # PD: the steady lag of a ramp is kv v / kp (20 ms); with feed-forward only the inertial torques are left
    np.testing.assert_allclose(lag[False], v * 80.0 / 4000.0, rtol=0.15, atol=2e-4)
    assert np.abs(lag[True]).max() < 0.1 * np.abs(lag[False]).max()
    # velocity mode: the commanded velocity is the feed-forward
    twin = TwinRobot(m, CellLayout(servo_velocity_feedforward=True, servo_feedforward_filter=0.01), q0=sc.robots.HOME)
    twin.command_joint_velocities(v)
    twin.step(800)
    assert np.abs(twin.target - twin.joint_positions()).max() < 0.1 * np.abs(lag[False]).max()


def test_integral_windup_is_bounded_and_frozen_in_saturation():
    layout = CellLayout(servo_integral_limit=0.2, **PID)
    twin, err, tau = _pushed(layout, force=(0.0, 600.0, 0.0), seconds=2.0)   # far beyond what the drives hold
    m = twin.model
    assert np.all(np.abs(twin.servo_integral_torque()) <= 0.2 * m.tau_max + 1e-9)
    assert np.all(np.abs(tau) <= m.tau_max + 1e-6)
    assert np.isfinite(err).all() and np.abs(err[-1]).max() > 1e-3          # it yields: the drive is saturated
    # released, it comes back to the target without a wound-up overshoot
    twin.data.xfrc_applied[:] = 0.0
    twin.step(3000)
    assert np.abs(twin.joint_positions() - sc.robots.HOME).max() < 1e-4
    twin.reset_servo_integral()
    assert not twin.servo_integral_torque().any()


def _cell(compiled: bool, layout: CellLayout):
    cw = Coworker(script=(Walk(((1.2, 1.2), (-1.2, 1.2)), speed=1.2),), seed=3)
    m = sc.robots.iiwa14()
    tool = ToolLoad(1.0, (0.0, 0.0, 0.05), np.eye(3) * 1e-3)
    if compiled:
        return TwinRobot(m, layout, coworker=cw, tool=tool, q0=sc.robots.HOME)
    return TwinRobot(m, layout, parts=(cw.mjcf_part(),), hooks=(cw.apply,), tool=tool, q0=sc.robots.HOME)


@pytest.mark.parametrize("velocity", [False, True])
def test_step_n_equals_n_steps_with_the_options_on(velocity):
    layout = CellLayout(servo_velocity_feedforward=True, servo_feedforward_filter=0.005, servo_setpoint_filter=0.01, **PID)
    fast, slow = _cell(True, layout), _cell(False, layout)
    for twin in (fast, slow):
        if velocity:
            twin.command_joint_velocities(np.linspace(-0.3, 0.3, 7))
        else:
            twin.command_joint_positions(sc.robots.HOME + 0.001)   # a step: feed-forward and integral both act
        twin.data.xfrc_applied[twin.mj.body("tool").id, :3] = (5.0, -8.0, 3.0)
    fast.step(137)
    fast.step(0)
    for _ in range(137):
        slow.step()
    for attr in ("qpos", "qvel", "qacc", "sensordata", "ctrl", "mocap_pos"):
        np.testing.assert_array_equal(getattr(fast.data, attr), getattr(slow.data, attr), err_msg=attr)
    np.testing.assert_array_equal(fast.servo_integral_torque(), slow.servo_integral_torque())
    assert np.abs(fast.servo_integral_torque()).max() > 0.1


def test_defaults_are_the_plain_pd_and_bad_options_are_refused():
    d = CellLayout()
    assert d.servo_ki == 0.0 and not d.servo_velocity_feedforward and d.servo_feedforward_filter == 0.0
    twin = TwinRobot(sc.robots.iiwa14(), q0=sc.robots.HOME)
    twin.command_joint_positions(sc.robots.HOME + 0.001)
    twin.step(50)
    assert not twin.servo_integral_torque().any()
    m = sc.robots.iiwa14()
    for bad in (dict(servo_ki=-1.0), dict(servo_ki=float("nan")), dict(servo_integral_limit=1.5),
                dict(servo_feedforward_filter=-0.01), dict(servo_setpoint_filter=-1.0), dict(servo_kv=float("nan"))):
        with pytest.raises(ModelError):
            cell_mjcf(m, CellLayout(**bad))
    with pytest.raises(InputTypeError):
        TwinRobot(m, CellLayout(servo_velocity_feedforward="yes"))


def test_setpoint_filter_is_the_same_first_order_lag_on_every_joint():
    """The servo follows the target through the drive's set-point filter; stiff gains then track it tightly."""
    m = sc.robots.iiwa14()
    layout = CellLayout(servo_kp=12000.0, servo_kv=600.0, servo_ki=180000.0, servo_velocity_feedforward=True,
                        servo_setpoint_filter=0.03)
    twin = TwinRobot(m, layout, q0=sc.robots.HOME)
    step = np.full(7, 1e-3)
    twin.command_joint_positions(sc.robots.HOME + step)
    moved = []
    for _ in range(300):
        twin.step()
        moved.append((twin.joint_positions() - sc.robots.HOME) / step)
    moved = np.array(moved)
    k = np.arange(1, 301)
    expected = 1.0 - (0.03 / 0.031) ** k           # the discrete first-order filter
    # every joint follows the same curve (so a straight line stays straight), to within a few % of the step
    assert np.abs(moved[29:] - expected[29:, None]).max() < 0.08
    assert np.abs(moved[-1] - 1.0).max() < 1e-2
    assert np.all(np.diff(moved[150:], axis=0) > -1e-3)   # no overshoot oscillation after the rise
