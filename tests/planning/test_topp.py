"""TOPP-RA with path-projected dynamics: limits hold, optimality vs toppra, typed errors."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import (
    ConfigurationError,
    InfeasiblePathError,
    InputShapeError,
    InputTypeError,
    InputValueError,
)
from safecobot.planning import ACTIVE_KINDS, JointPath, Limits, sample_path, time_optimal

WAYPOINTS = np.deg2rad([[0, 20, 0, -70, 0, 90, 0], [40, 40, 20, -60, 30, 60, 40], [90, 10, -10, -90, -20, 80, 90]])


def _loaded(mass=8.0):
    return sc.robots.iiwa14().with_payload(mass, [0.0, 0.0, 0.08], np.diag([0.04, 0.04, 0.03]))


def _limits(model, tf=0.45, qdd=20.0):
    return Limits.for_model(model, qdd, torque_fraction=tf)


def _ratios(model, plan):
    """Velocity, acceleration and torque ratios at the grid points, recomputed by RNEA."""
    g = plan.grid
    lim = plan.limits
    out = []
    for i in range(len(g.s) - 1):
        sd, sdd = plan.sd[i], plan.sdd[i]
        qd = g.qs[i] * sd
        qdd = g.qs[i] * sdd + g.qss[i] * sd * sd
        tau = sc.dynamics.inverse_dynamics(model, g.q[i], qd, qdd)
        out.append((np.abs(qd) / lim.qd_max, np.abs(qdd) / lim.qdd_max, np.abs(tau) / lim.tau_max))
    return np.array(out)  # (N - 1, 3, n)


def test_limits_hold_and_bind():
    model = _loaded()
    plan = time_optimal(model, JointPath(WAYPOINTS), _limits(model), points=100)
    r = _ratios(model, plan)
    assert r.max() <= 1.0 + 1e-7
    # time-optimal: in every interval some limit is (nearly) active
    assert (r.max(axis=(1, 2)) > 0.999).mean() > 0.9
    assert plan.sd[0] == 0.0 and plan.sd[-1] == 0.0
    kinds = {ACTIVE_KINDS[k] for k in plan.active_kind}
    assert {"torque", "velocity", "acceleration"} <= kinds
    # the reported torque-active intervals really are at the torque limit
    tau_active = plan.active_kind == ACTIVE_KINDS.index("torque")
    j = plan.active_joint[tau_active] - 1
    assert np.all(r[tau_active, 2, j] > 1 - 1e-6)
    # planned torques equal RNEA of the plan
    np.testing.assert_allclose(plan.tau[:-1] / plan.limits.tau_max, r[:, 2] * np.sign(plan.tau[:-1]), atol=1e-9)


def test_sampled_trajectory_consistent():
    model = _loaded()
    plan = time_optimal(model, JointPath(WAYPOINTS), _limits(model), points=60)
    t, q, qd, _qdd = plan.sample(0.001)
    assert t[0] == 0.0 and t[-1] == pytest.approx(plan.duration)
    np.testing.assert_allclose(q[0], WAYPOINTS[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], WAYPOINTS[-1], atol=1e-9)
    fd = np.gradient(q, t, axis=0)
    assert np.abs(fd[1:-1] - qd[1:-1]).max() < 0.02
    # between grid points limits hold up to the discretisation error
    assert (np.abs(qd) / plan.limits.qd_max).max() < 1.02


def test_payload_slows_down_when_torque_bound():
    light = _loaded(0.5)
    heavy = _loaded(12.0)
    lim = Limits(light.qd_max, np.full(7, 30.0), light.tau_max * 0.45)
    grid = sample_path(JointPath(WAYPOINTS), 100)
    assert time_optimal(heavy, grid, lim).duration > time_optimal(light, grid, lim).duration


def test_without_torque_and_acceleration_only():
    model = sc.robots.iiwa14()
    lim = Limits.for_model(model, 5.0, torque_fraction=None)
    plan = time_optimal(model, JointPath(WAYPOINTS), lim)
    assert plan.tau is None
    assert ACTIVE_KINDS[plan.active_kind[0]] == "acceleration"


def test_rest_to_rest_single_joint_bang_bang():
    """One joint, no torque limit, acceleration-only: analytic minimum time 2 sqrt(L / a)."""
    model = sc.robots.iiwa14()
    wp = np.tile(sc.robots.HOME, (2, 1))
    wp[1, 0] += 0.5
    lim = Limits(np.full(7, 100.0), np.full(7, 2.0), None)
    plan = time_optimal(model, JointPath(wp), lim, points=201)  # the switch on a grid point
    assert plan.duration == pytest.approx(2 * np.sqrt(0.5 / 2.0), rel=1e-9)


def test_infeasible_gravity():
    model = _loaded(12.0)
    lim = Limits.for_model(model, 10.0, torque_fraction=0.1)
    with pytest.raises(InfeasiblePathError, match=r"controllable set is empty at grid point \d+ .*gravity") as err:
        time_optimal(model, JointPath(WAYPOINTS), lim)
    assert 0 <= err.value.index < 100 and f"grid point {err.value.index} " in str(err.value)


def test_a_start_speed_outside_the_controllable_set_is_infeasible_at_index_0():
    model = sc.robots.iiwa14()
    with pytest.raises(InfeasiblePathError, match="the start speed sd = 100 is outside the controllable set") as err:
        time_optimal(model, JointPath(WAYPOINTS), Limits.for_model(model, 5.0), points=30, sd_start=100.0)
    assert err.value.index == 0


def test_bad_input():
    model = sc.robots.iiwa14()
    path = JointPath(WAYPOINTS)
    # the limits are settings of the planner
    with pytest.raises(ConfigurationError, match="qdd_max must be finite and > 0 for every joint"):
        Limits.for_model(model, -1.0)
    with pytest.raises(ConfigurationError, match=r"torque_fraction must be in \(0, 1\], got 1.5"):
        Limits.for_model(model, 5.0, torque_fraction=1.5)
    with pytest.raises(ConfigurationError, match=r"qdd_max must be a scalar or have shape \(7,\), got \(3,\)"):
        Limits.for_model(model, np.ones(3))
    with pytest.raises(ConfigurationError, match=r"qdd_max must be a scalar or have shape \(2,\)"):
        Limits(np.ones(2), np.ones(3), None)
    with pytest.raises(ConfigurationError, match="tau_max must be finite"):
        Limits(np.ones(2), np.ones(2), np.array([1.0, np.nan]))
    with pytest.raises(InputTypeError):
        time_optimal(model, path, {"qd_max": 1})
    with pytest.raises(InputTypeError):
        time_optimal("iiwa", path, Limits.for_model(model, 5.0))
    with pytest.raises(InputShapeError):
        time_optimal(sc.robots.planar(6), path, Limits.for_model(sc.robots.planar(6), 5.0))
    with pytest.raises(InputValueError, match="points must be an int >= 2, got 1"):
        time_optimal(model, path, Limits.for_model(model, 5.0), points=1)
    plan = time_optimal(model, path, Limits.for_model(model, 5.0), points=20)
    with pytest.raises(InputValueError, match="dt must be > 0 s"):
        plan.sample(0.0)
    with pytest.raises(InputValueError, match="time must lie in"):
        plan.state_at([plan.duration + 1.0])
    with pytest.raises(InputValueError, match="sd_start and sd_end must be >= 0"):
        time_optimal(model, path, Limits.for_model(model, 5.0), sd_start=-1.0)


toppra = pytest.importorskip("toppra")


def _toppra_duration(model, path, lim, grid):
    import toppra.algorithm as algo
    import toppra.constraint as tc

    toppra.setup_logging("WARNING")
    coll = tc.DiscretizationType.Collocation
    cons = [
        tc.JointVelocityConstraint(np.c_[-lim.qd_max, lim.qd_max]),
        tc.JointAccelerationConstraint(np.c_[-lim.qdd_max, lim.qdd_max], discretization_scheme=coll),
        tc.JointTorqueConstraint(
            lambda q, qd, qdd: sc.dynamics.inverse_dynamics(model, q, qd, qdd),
            np.c_[-lim.tau_max, lim.tau_max],
            np.zeros(model.n),
            discretization_scheme=coll,
        ),
    ]
    inst = algo.TOPPRA(
        cons,
        toppra.SplineInterpolator(path.s_knots, path.waypoints, bc_type=path.bc_type),
        gridpoints=grid,
        solver_wrapper="seidel",
    )
    _, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
    ds = np.diff(grid)
    return float(np.sum(2 * ds / (sd[:-1] + sd[1:]))), sd


@pytest.mark.parametrize("case", ["iiwa14-spline", "iiwa7-spline"])
def test_matches_toppra(case):
    if case == "iiwa14-spline":
        model, wp, lim_args = _loaded(), WAYPOINTS, (20.0, 0.45)
    else:
        model = sc.robots.iiwa7().with_payload(6.0, [0.02, 0.0, 0.1], np.diag([0.03, 0.03, 0.02]))
        wp = np.deg2rad([[-60, 30, 0, -80, 0, 70, 0], [0, 50, 10, -50, 20, 60, 30], [70, 25, -20, -95, -10, 75, 60]])
        lim_args = (20.0, 0.8)
    path = JointPath(wp)
    lim = Limits.for_model(model, lim_args[0], torque_fraction=lim_args[1])
    plan = time_optimal(model, path, lim, points=100)
    d_tp, sd_tp = _toppra_duration(model, path, lim, plan.grid.s)
    assert plan.duration == pytest.approx(d_tp, rel=1e-3)  # issue target 1 %; measured ~1e-8
    np.testing.assert_allclose(plan.sd, sd_tp, atol=1e-4)
