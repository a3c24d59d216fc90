"""The damped-Newton avoidance controller for the iiwa: it reaches goals, keeps clear, respects every limit."""

import numpy as np
import pytest

from safecobot import geometry, kinematics, robots
from safecobot.control.newton import NewtonAvoidanceController
from safecobot.control.newton import _kernels as PK
from safecobot.errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError

MODEL = robots.iiwa14("media_flange_electric")
DT = 0.001
ZERO_QD = np.zeros(MODEL.n)


def _start():
    T = kinematics.tcp_pose(MODEL, robots.HOME)
    T[:3, 3] = (0.55, -0.40, 0.35)
    return kinematics.inverse(MODEL, T, robots.HOME).q


def _run(ctrl, goal, steps, obstacles=None, static=None):
    """Kinematic loop: q integrates the command exactly (an ideal servo)."""
    static = np.zeros((0, 7)) if static is None else static
    q = _start()
    worst, d_min = 0.0, np.inf
    all_obs = static if obstacles is None else np.vstack([static, obstacles])
    for _ in range(steps):
        qd, info = ctrl.step(q, ZERO_QD, goal, obstacles)
        worst = max(worst, float(np.max(np.abs(qd) / MODEL.qd_max)))
        tcp_speed = float(np.linalg.norm(kinematics.jacobian(MODEL, q)[:3] @ qd))
        assert tcp_speed <= ctrl.v_max * (1 + 1e-9)
        q = q + qd * DT
        assert np.all(q >= MODEL.q_min) and np.all(q <= MODEL.q_max)
        if len(all_obs):
            tab = kinematics.capsule_table(MODEL, q)
            d_min = min(
                d_min,
                float(
                    geometry.pairwise(
                        tab[:, :3], tab[:, 3:6], tab[:, 6], all_obs[:, :3], all_obs[:, 3:6], all_obs[:, 6]
                    ).distance
                ),
            )
    return q, info, worst, d_min


def test_reaches_a_free_goal_like_damped_least_squares_ik():
    ctrl = NewtonAvoidanceController(MODEL, dt=DT)
    goal = kinematics.tcp_pose(MODEL, _start())[:3, 3] + np.array([-0.1, 0.2, 0.1])
    q, info, worst, _ = _run(ctrl, goal, 8000)
    assert np.linalg.norm(kinematics.tcp_pose(MODEL, q)[:3, 3] - goal) < 2e-3
    assert info.tcp_error < 2e-3 and worst <= 0.8 + 1e-9
    assert info.damping == pytest.approx(ctrl.params.lambda_max)  # H is rank-deficient: full damping


def test_bends_around_a_post_beside_the_straight_line_without_touching_it():
    """The straight TCP line passes 9 cm from the post's surface: the forearm would hit it."""
    post = np.array([[0.68, 0.0, 0.0, 0.68, 0.0, 0.45, 0.04]])
    ctrl = NewtonAvoidanceController(MODEL, dt=DT, static_obstacles=post)
    goal = np.array([0.55, 0.40, 0.35])
    q, info, _, d_min = _run(ctrl, goal, 9000, static=post)
    free = NewtonAvoidanceController(MODEL, dt=DT)
    _, _, _, d_free = _run(free, goal, 9000, static=post)
    assert d_free < 0.0 < ctrl.params.rho0 * 0.5 < d_min  # without the post in the potential it would hit it
    assert info.d_min > 0
    assert np.linalg.norm(kinematics.tcp_pose(MODEL, q)[:3, 3] - goal) < 0.03


def test_step_matches_the_composed_numpy_step():
    """One cycle = -gain (H + lambda I)^-1 g from SpatialPotential, then the limits of control.limits."""
    from safecobot.control.limits import apply_limits

    obs = np.array([[0.5, 0.2, 0.1, 0.5, 0.2, 0.6, 0.05]])
    ctrl = NewtonAvoidanceController(MODEL, dt=DT, limit_margin=0.0)
    q, goal = _start(), np.array([0.5, 0.3, 0.4])
    qd, info = ctrl.step(q, ZERO_QD, goal, obs)
    ev = ctrl.potential.evaluate(q, goal, obs, ctrl.planes)
    s = np.empty(MODEL.n)
    PK.newton_direction(ev.H, ev.g, ctrl.params.eps, ctrl.params.lambda_max, s)
    want, flags, _ = apply_limits(
        -ctrl.gain * s, q, MODEL.q_min, MODEL.q_max, 0.8 * MODEL.qd_max, ctrl.limit_zone, ev.tcp_jacobian, ctrl.v_max
    )
    np.testing.assert_allclose(qd, want, rtol=1e-12, atol=1e-15)
    assert info.limit_flags == flags and info.d_min == pytest.approx(ev.d_min)


def test_inactive_mode_ignores_the_coworker_but_not_the_fixtures():
    post = np.array([[0.62, 0.0, 0.0, 0.62, 0.0, 0.45, 0.04]])
    arm = np.array([[0.55, -0.2, 0.35, 0.55, -0.2, 0.55, 0.05]])
    ctrl = NewtonAvoidanceController(MODEL, dt=DT, static_obstacles=post)
    q, goal = _start(), np.array([0.55, 0.0, 0.35])
    _, on = ctrl.step(q, ZERO_QD, goal, arm, active=True)
    d_on = on.d_min
    _, off = ctrl.step(q, ZERO_QD, goal, arm, active=False)
    assert d_on < off.d_min  # the coworker's capsule is nearer than the post
    tab = kinematics.capsule_table(MODEL, q)
    assert off.d_min == pytest.approx(
        geometry.pairwise(tab[:, :3], tab[:, 3:6], tab[:, 6], post[:, :3], post[:, 3:6], post[:, 6]).distance
    )


def test_a_joint_at_its_limit_is_only_moved_away_and_out_is_filled():
    ctrl = NewtonAvoidanceController(MODEL, dt=DT)
    q = _start()
    q[1] = MODEL.q_max[1] - 0.01  # inside the margin
    out = np.empty(MODEL.n)
    qd, _ = ctrl.step(q, ZERO_QD, np.array([0.9, 0.0, 0.2]), out=out)
    assert qd is out and qd[1] <= 0.0


def test_bad_inputs_raise_typed_errors():
    ctrl = NewtonAvoidanceController(MODEL, dt=DT)
    q, goal = _start(), np.array([0.5, 0.0, 0.4])
    with pytest.raises(NonFiniteError, match=r"q holds NaN or infinity at flat indices \[0, 1, 2, 3, 4, 5, 6\]"):
        ctrl.step(q * np.nan, ZERO_QD, goal)
    with pytest.raises(NonFiniteError, match="obstacles holds NaN or infinity"):
        ctrl.step(q, ZERO_QD, goal, np.full((1, 7), np.inf))
    with pytest.raises(InputShapeError, match=r"obstacles must have shape \(m, 7\)"):
        ctrl.step(q, ZERO_QD, goal, np.zeros((1, 6)))
    with pytest.raises(InputValueError, match=r"capsule radii \(column 6\) must be >= 0, got \[-0.1\]"):
        ctrl.step(q, ZERO_QD, goal, np.array([[0, 0, 0, 0, 0, 1, -0.1]]))
    with pytest.raises(InputShapeError, match=r"q must have shape \(7,\)"):
        ctrl.step(q[:5], ZERO_QD, goal)
    with pytest.raises(InputShapeError, match="at most 32 moving obstacles, got 40"):
        ctrl.step(q, ZERO_QD, goal, np.zeros((40, 7)))  # beyond max_obstacles
    with pytest.raises(ConfigurationError, match="limit_zone"):
        NewtonAvoidanceController(MODEL, dt=DT, limit_zone=1e-4)
    with pytest.raises(ConfigurationError, match="gain"):
        NewtonAvoidanceController(MODEL, dt=DT, gain=-1.0)
    with pytest.raises(ConfigurationError, match="max_obstacles"):
        NewtonAvoidanceController(MODEL, dt=DT, max_obstacles=-1)
    with pytest.raises(InputValueError, match="static_obstacles: capsule radii"):
        NewtonAvoidanceController(MODEL, static_obstacles=np.zeros((1, 7)) - 1.0)
    assert np.all(ctrl.step(q, ZERO_QD, goal)[0] == ctrl.step(q, ZERO_QD, goal)[0])
    with pytest.raises(InputValueError, match="unit vectors"):
        NewtonAvoidanceController(MODEL, planes=[[0.0, 0.0, 2.0, 0.0]])  # not a unit normal


def test_satisfies_the_cell_controller_protocol_and_checks_qd():
    from safecobot.cell import ControlInfo, JointVelocityController

    ctrl = NewtonAvoidanceController(MODEL, dt=DT)
    assert isinstance(ctrl, JointVelocityController)
    q = 0.5 * (MODEL.q_min + MODEL.q_max)
    _, info = ctrl.step(q, ZERO_QD, np.array([0.6, 0.0, 0.4]), np.zeros((0, 7)), np.zeros((0, 2, 3)))
    assert isinstance(info, ControlInfo)
    assert info.limited_velocity in (True, False) and info.limited_position in (True, False)
    with pytest.raises(InputShapeError, match="qd must have shape"):
        ctrl.step(q, np.zeros(3), np.array([0.6, 0.0, 0.4]))
