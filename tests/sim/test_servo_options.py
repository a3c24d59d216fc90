"""The twin servo's options (CellLayout): integral action with anti-windup, velocity and model-based torque
feed-forward, the first- and second-order set-point filter."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError
from safecobot.sim import PRECISION_SERVO, CellLayout, Coworker, ToolLoad, TwinRobot, Walk, cell_mjcf, load_cell

PID = dict(servo_kv=250.0, servo_ki=60000.0)  # a PID on the default kp 4000 (T_i = kp / ki = 67 ms)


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
    v = np.array([0.2, -0.15, 0.2, 0.25, -0.3, 0.3, 0.4])  # rad/s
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
    twin, err, tau = _pushed(layout, force=(0.0, 600.0, 0.0), seconds=2.0)  # far beyond what the drives hold
    m = twin.model
    assert np.all(np.abs(twin.servo_integral_torque()) <= 0.2 * m.tau_max + 1e-9)
    assert np.all(np.abs(tau) <= m.tau_max + 1e-6)
    assert np.isfinite(err).all() and np.abs(err[-1]).max() > 1e-3  # it yields: the drive is saturated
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
@pytest.mark.parametrize("dynamics", [False, True])
def test_step_n_equals_n_steps_with_the_options_on(velocity, dynamics):
    extra = (
        dict(servo_dynamics_feedforward=True, servo_setpoint_filter2=0.006, servo_acceleration_filter=0.002)
        if dynamics
        else {}
    )
    layout = CellLayout(
        servo_velocity_feedforward=True, servo_feedforward_filter=0.005, servo_setpoint_filter=0.01, **PID, **extra
    )
    fast, slow = _cell(True, layout), _cell(False, layout)
    for twin in (fast, slow):
        if velocity:
            twin.command_joint_velocities(np.linspace(-0.3, 0.3, 7))
        else:
            twin.command_joint_positions(sc.robots.HOME + 0.001)  # a step: feed-forward and integral both act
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
    for bad in (
        dict(servo_ki=-1.0),
        dict(servo_ki=float("nan")),
        dict(servo_integral_limit=1.5),
        dict(servo_feedforward_filter=-0.01),
        dict(servo_setpoint_filter=-1.0),
        dict(servo_kv=float("nan")),
    ):
        with pytest.raises(ConfigurationError, match=next(iter(bad))):
            cell_mjcf(m, CellLayout(**bad))
    with pytest.raises(ConfigurationError, match="servo_velocity_feedforward must be a bool"):
        TwinRobot(m, CellLayout(servo_velocity_feedforward="yes"))
    assert not d.servo_dynamics_feedforward and d.servo_setpoint_filter2 == 0.0 and d.servo_acceleration_filter == 0.0


@pytest.mark.parametrize(
    "bad, what",
    [
        (dict(servo_dynamics_feedforward="yes", servo_velocity_feedforward=True), "must be a bool"),
        (dict(servo_dynamics_feedforward=1, servo_velocity_feedforward=True), "must be a bool"),
        (dict(servo_dynamics_feedforward=True), "needs servo_velocity_feedforward=True"),
        (dict(servo_setpoint_filter2=0.01), "needs servo_setpoint_filter > 0 s"),  # a second stage without a first
        (dict(servo_setpoint_filter=0.01, servo_setpoint_filter2=-0.01), "time constant >= 0 s"),
        (dict(servo_setpoint_filter=0.01, servo_setpoint_filter2=float("inf")), "must be finite"),
        (dict(servo_acceleration_filter=float("nan")), "must be finite"),
        (dict(servo_acceleration_filter="0.01"), "must be a number"),
    ],
)
def test_bad_dynamics_feedforward_options_are_refused(bad, what):
    with pytest.raises(ConfigurationError, match=what):
        CellLayout(**bad)


def _reference_cycles(model, layout, tool, q0, targets, force):
    """The servo cycle written out in Python on MuJoCo's own step (the kernel's reference implementation).

    Position mode, one target per cycle; returns the joint positions after each cycle (k, n).
    """
    import mujoco

    mj, data = load_cell(model, layout, tool=tool, mujoco_gravcomp=False)
    dyn = model.with_payload(tool.mass, tool.com, tool.inertia)
    n, dt = model.n, layout.timestep
    qa = np.array([mj.joint(f"joint{i + 1}").qposadr[0] for i in range(n)])
    va = np.array([mj.joint(f"joint{i + 1}").dofadr[0] for i in range(n)])
    data.qpos[qa] = q0
    mujoco.mj_forward(mj, data)
    kp, kv, ki = layout.servo_kp, layout.servo_kv, layout.servo_ki
    sp = dt / (layout.servo_setpoint_filter + dt)
    sp2 = dt / (layout.servo_setpoint_filter2 + dt)
    ffa = dt / (layout.servo_feedforward_filter + dt)
    acca = dt / (layout.servo_acceleration_filter + dt)
    imax = layout.servo_integral_limit * model.tau_max / ki if ki > 0.0 else np.zeros(n)
    ref, ref2, prev = q0.copy(), q0.copy(), q0.copy()
    vel, prev_vel, acc, integral = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    data.xfrc_applied[mj.body("tool").id, :3] = force
    out = []
    for target in targets:
        q, qd = data.qpos[qa].copy(), data.qvel[va].copy()
        r = target.copy()
        for j in range(n):
            if sp < 1.0:
                ref[j] += sp * (target[j] - ref[j])
                r[j] = ref[j]
                if sp2 < 1.0:
                    ref2[j] += sp2 * (r[j] - ref2[j])
                    r[j] = ref2[j]
            if layout.servo_velocity_feedforward:
                v = (r[j] - prev[j]) / dt
                prev[j] = r[j]
                vel[j] += ffa * (v - vel[j])
                if layout.servo_dynamics_feedforward:
                    a = (vel[j] - prev_vel[j]) / dt
                    prev_vel[j] = vel[j]
                    acc[j] += acca * (a - acc[j])
        if layout.servo_dynamics_feedforward:
            tau = sc.dynamics.inverse_dynamics(dyn, q, vel, acc)
        else:
            tau = sc.dynamics.gravity_torques(dyn, q)
        for j in range(n):
            bias = tau[j]
            if layout.servo_velocity_feedforward:
                bias += kv * vel[j]
                if layout.servo_dynamics_feedforward:
                    bias += kv * dt * acc[j]
            if ki > 0.0:
                e = r[j] - q[j]
                nxt = min(max(integral[j] + e * dt, -imax[j]), imax[j])
                u = kp * e - kv * qd[j] + bias + ki * nxt
                if not (abs(u) > model.tau_max[j] and u * e > 0.0):
                    integral[j] = nxt
                bias += ki * integral[j]
            data.ctrl[j] = r[j] + bias / kp
        mujoco.mj_step(mj, data)
        out.append(data.qpos[qa].copy())
    return np.array(out)


@pytest.mark.parametrize("dynamics", [False, True])
def test_the_compiled_servo_cycle_equals_its_python_reference(dynamics):
    """Bit for bit: with the option off the twin is the servo it was (gravity only); on, the RNEA feed-forward."""
    m = sc.robots.iiwa14()
    tool = ToolLoad(1.2, (0.0, 0.0, 0.05), np.diag([4e-3, 4e-3, 2e-3]))
    layout = CellLayout(
        **{
            **PRECISION_SERVO,
            "servo_dynamics_feedforward": dynamics,
            "servo_acceleration_filter": 0.003 if dynamics else 0.0,
        }
    )
    k = np.arange(1, 401)[:, None] * 1e-3
    targets = sc.robots.HOME + 0.2 * np.sin(2.0 * k) * np.linspace(0.5, 1.0, 7)
    force = (4.0, -6.0, 9.0)
    ref = _reference_cycles(m, layout, tool, sc.robots.HOME, targets, force)
    twin = TwinRobot(m, layout, tool=tool, q0=sc.robots.HOME)
    twin.data.xfrc_applied[twin.mj.body("tool").id, :3] = force
    q = []
    for target in targets:
        twin.command_joint_positions(target)
        twin.step()
        q.append(twin.joint_positions())
    np.testing.assert_array_equal(np.array(q), ref)
    assert np.abs(ref[-1] - sc.robots.HOME).max() > 0.1  # it moved


def _tracking_error(layout, tool, seconds=3.0):
    """Stream a smooth joint trajectory (0.5 Hz, up to 0.8 rad/s, 2.5 rad/s^2); max |target - q| per joint [rad]."""
    m = sc.robots.iiwa14()
    amp = np.array([0.3, 0.25, 0.3, 0.3, 0.4, 0.4, 0.5])
    twin = TwinRobot(m, layout, tool=tool, q0=sc.robots.HOME)
    err = []
    for k in range(1, int(seconds * 1000) + 1):
        target = sc.robots.HOME + amp * 0.5 * (1.0 - np.cos(np.pi * k * 1e-3))
        q = twin.joint_positions()  # the state the cycle starts from: its target is to be there
        twin.command_joint_positions(target)
        twin.step()
        if k > 50:
            err.append(target - q)
    return np.abs(np.array(err)).max(axis=0)


def test_dynamics_feedforward_cuts_the_tracking_error_of_a_smooth_trajectory():
    tool = ToolLoad(1.2, (0.0, 0.0, 0.05), np.diag([4e-3, 4e-3, 2e-3]))
    servo = {k: PRECISION_SERVO[k] for k in ("servo_kp", "servo_kv", "servo_ki")}  # the hand-guiding gains
    servo["servo_velocity_feedforward"] = True
    plain = _tracking_error(CellLayout(**servo), tool)
    model_based = _tracking_error(CellLayout(servo_dynamics_feedforward=True, **servo), tool)
    print(
        f"largest tracking error, velocity feed-forward {plain.max() * 1e6:.1f} µrad (joint {plain.argmax() + 1}), "
        f"model-based {model_based.max() * 1e6:.2f} µrad"
    )
    # the PD with velocity feed-forward lags under the arm's inertial and Coriolis torques (~0.3 mrad on the
    # heavy joints); with M qdd + C qd fed forward only a few µrad of discretisation are left
    assert plain.max() > 1e-4
    assert model_based.max() < 1e-5
    assert np.all(model_based < 0.1 * plain)


def test_second_order_setpoint_keeps_the_feedforward_torque_of_a_step_bounded():
    """A target step through a first-order set point is a jump of its velocity, an acceleration impulse."""
    m = sc.robots.iiwa14()
    peak = {}
    for name, filt in (
        ("first", dict(servo_setpoint_filter=0.03)),
        ("second", dict(servo_setpoint_filter=0.015, servo_setpoint_filter2=0.015)),
    ):
        layout = CellLayout(
            **{**PRECISION_SERVO, **filt, "servo_setpoint_filter2": filt.get("servo_setpoint_filter2", 0.0)}
        )
        twin = TwinRobot(m, layout, q0=sc.robots.HOME)
        twin.command_joint_positions(sc.robots.HOME)
        twin.step(300)
        hold = twin.measured_torques()
        twin.command_joint_positions(sc.robots.HOME + 1e-3)
        dtau, q = [], []
        for _ in range(300):
            twin.step()
            dtau.append(twin.measured_torques() - hold)
            q.append(twin.joint_positions() - sc.robots.HOME)
        peak[name] = np.abs(dtau).max(axis=0)
        print(
            f"1 mrad step, {name}-order set point: peak torque change "
            + " ".join(f"{x:.1f}" for x in peak[name])
            + f" N m; largest q {np.max(q) * 1e3:.4f} mrad"
        )
        if name == "second":  # smooth, no overshoot, at the target
            assert np.max(q) < 1e-3 + 1e-6
            np.testing.assert_allclose(q[-1], 1e-3, atol=1e-6)
    assert peak["first"][:2].min() > 100.0  # M qdd of the jump on the heavy joints
    assert peak["second"].max() < 25.0


def test_setpoint_filter_is_the_same_first_order_lag_on_every_joint():
    """The servo follows the target through the drive's set-point filter; stiff gains then track it tightly."""
    m = sc.robots.iiwa14()
    gains = {k: PRECISION_SERVO[k] for k in ("servo_kp", "servo_kv", "servo_ki")}
    layout = CellLayout(**gains, servo_velocity_feedforward=True, servo_setpoint_filter=0.03)
    twin = TwinRobot(m, layout, q0=sc.robots.HOME)
    step = np.full(7, 1e-3)
    twin.command_joint_positions(sc.robots.HOME + step)
    moved = []
    for _ in range(300):
        twin.step()
        moved.append((twin.joint_positions() - sc.robots.HOME) / step)
    moved = np.array(moved)
    k = np.arange(1, 301)
    expected = 1.0 - (0.03 / 0.031) ** k  # the discrete first-order filter
    # every joint follows the same curve (so a straight line stays straight), to within a few % of the step
    assert np.abs(moved[29:] - expected[29:, None]).max() < 0.08
    assert np.abs(moved[-1] - 1.0).max() < 1e-2
    assert np.all(np.diff(moved[150:], axis=0) > -1e-3)  # no overshoot oscillation after the rise


def _pid_model(J, kp, kv, ki, tau, n, dt=1e-3):
    """One joint of inertia J [kg m^2] under the servo's PID and a step torque tau [N m] at t = 0 (target 0).

    The twin's cycle: integral of (target - q) first, then MuJoCo's implicitfast step (damping implicit:
    the step's inertia is J + kv dt; position from the new velocity). Returns q after each step [rad]."""
    q = v = integral = 0.0
    out = np.empty(n)
    for k in range(n):
        integral -= q * dt
        v += dt * (-kp * q + ki * integral - kv * v + tau) / (J + kv * dt)
        q += dt * v
        out[k] = q
    return out


def _joint_torque_step(layout, tool, joint, tau, n):
    """Hold HOME, apply a step torque tau [N m] on one joint; that joint's deflection after each cycle [rad]."""
    m = sc.robots.iiwa14()
    twin = TwinRobot(m, layout, tool=tool, q0=sc.robots.HOME)
    twin.command_joint_positions(sc.robots.HOME)
    twin.step(300)
    q0 = twin.joint_positions()[joint]
    twin.data.qfrc_applied[twin.mj.joint(f"joint{joint + 1}").dofadr[0]] = tau
    out = np.empty(n)
    for k in range(n):
        twin.step()
        out[k] = twin.joint_positions()[joint] - q0
    return out


def test_precision_servo_joints_follow_the_third_order_model_and_its_stability_limit():
    """Per joint the servo is J s^3 + kv s^2 + kp s + ki with J = M_jj (others held): stable for ki < kv kp / J.

    A step torque on each joint returns as the model predicts (to a few % of the peak; the PI pair's damping
    kp / (2 sqrt(kv ki)) makes it swing through zero, by ~25-35 %); on joint 2, the heaviest, ki 15 % below
    kv kp / J2 decays and 15 % above it grows.
    """
    tool = ToolLoad(1.2, (0.0, 0.0, 0.05), np.diag([4e-3, 4e-3, 2e-3]))
    m = sc.robots.iiwa14()
    J = np.diag(sc.dynamics.mass_matrix(m.with_payload(tool.mass, tool.com, tool.inertia), sc.robots.HOME))
    kp, kv, ki = (PRECISION_SERVO[k] for k in ("servo_kp", "servo_kv", "servo_ki"))
    layout = CellLayout(**PRECISION_SERVO)
    for j in range(7):
        twin = _joint_torque_step(layout, tool, j, 5.0, 1000)
        model = _pid_model(J[j], kp, kv, ki, 5.0, 1000)
        peak = np.abs(model).max()
        swing = -twin.min() / twin.max()
        print(
            f"joint {j + 1}: J {J[j]:.3f} kg m^2, margin kv kp / (J ki) {kv * kp / (J[j] * ki):.1f}, "
            f"peak {twin.max() * 1e6:.1f} µrad (model {peak * 1e6:.1f}), swing through zero {swing:.0%}, "
            f"|twin - model| <= {np.abs(twin - model).max() / peak:.1%} of the peak"
        )
        assert np.abs(twin - model).max() < 0.05 * peak
        assert 0.1 < swing < 0.4 and np.abs(twin[-100:]).max() < 0.05 * peak  # underdamped, settled in 1 s
    limit = kv * kp / J[1]
    late = {}
    for f in (0.85, 1.15):
        q = _joint_torque_step(CellLayout(**{**PRECISION_SERVO, "servo_ki": f * limit}), tool, 1, 5.0, 2000)
        late[f] = np.abs(q[1500:]).max() / np.abs(q[:300]).max()
    print(f"joint 2, ki = 0.85 / 1.15 x kv kp / J2: late amplitude / first peak {late[0.85]:.2f} / {late[1.15]:.1f}")
    assert late[0.85] < 1.0 and late[1.15] > 5.0
    # the 1 ms discrete loop of _pid_model (state q, v, integral) loses stability at the continuous limit
    dt = 1e-3

    def radius(J_j, ki_j):
        a = dt / (J_j + kv * dt)
        row_v = [-a * (kp + ki_j * dt), 1.0 - a * kv, a * ki_j]
        A = np.array([[1.0 + dt * row_v[0], dt * row_v[1], dt * row_v[2]], row_v, [-dt, 0.0, 1.0]])
        return np.abs(np.linalg.eigvals(A)).max()

    for j in range(7):
        lim = kv * kp / J[j]
        assert radius(J[j], ki) < 1.0 and radius(J[j], 0.99 * lim) < 1.0 < radius(J[j], 1.01 * lim)
