"""AvoidanceController: API, typed errors, behaviour on the iiwa 14 (kinematic integration q += qd dt)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import safecobot as sc
from safecobot.control import AvoidanceConfig, AvoidanceController, AvoidanceInfo, max_step_change
from safecobot.errors import (
    ConfigurationError,
    InputShapeError,
    InputTypeError,
    InputValueError,
    ModelError,
    NonFiniteError,
)

M = sc.robots.iiwa14()
CFG = AvoidanceConfig()
HOME = sc.robots.HOME
P0 = sc.kinematics.tcp_pose(M, HOME)[:3, 3]  # TCP at home [m]


def forearm(y, z=P0[2] + 0.05, radius=0.05):
    """A human forearm along x beside the robot's wrist, at lateral position y [m]."""
    return np.array([[P0[0] - 0.2, y, z, P0[0] + 0.3, y, z, radius]])


@pytest.fixture(scope="module")
def ctrl():
    return AvoidanceController(M)


# ------------------------------------------------------------------------------------------- API
def test_step_returns_command_and_a_reused_record(ctrl):
    ctrl.reset()
    qd, info = ctrl.step(HOME, np.zeros(7), P0, forearm(0.2))
    assert qd.shape == (7,) and qd.dtype == np.float64 and isinstance(info, AvoidanceInfo)
    assert info is ctrl.info and info.robot_capsule == 3 and info.link == 7 and info.human_capsule == 0
    kept = info.copy()
    out = np.empty(7)
    qd2, info2 = ctrl.step(HOME, qd, P0, forearm(0.3), out=out)
    assert qd2 is out and info2 is info and info.d_min > kept.d_min  # the record is overwritten, the copy is not
    d = info.as_dict()
    assert set(d) >= {
        "d_min",
        "r1",
        "r2",
        "s",
        "v_rel",
        "v_rep",
        "gamma",
        "beta",
        "robot_capsule",
        "link",
        "human_capsule",
        "limited",
    } and isinstance(d["r1"], list)


def test_info_geometry_is_consistent(ctrl):
    ctrl.reset()
    H = forearm(0.2)
    _, info = ctrl.step(HOME, np.zeros(7), P0, H)
    r1, r2, s = info.r1, info.r2, info.s
    np.testing.assert_allclose(s, (r1 - r2) / np.linalg.norm(r1 - r2), atol=1e-14)  # eq. 3.24
    A = sc.kinematics.capsule_table(M, HOME)
    ref = min(
        (sc.geometry.capsule_distance(a[:3], a[3:6], a[6], H[0, :3], H[0, 3:6], H[0, 6]).distance, i)
        for i, a in enumerate(A)
    )
    assert info.d_min == pytest.approx(ref[0], abs=1e-14) and info.robot_capsule == ref[1]
    assert info.d_min == pytest.approx(np.linalg.norm(r1 - r2) - A[info.robot_capsule, 6] - H[0, 6], abs=1e-14)
    np.testing.assert_allclose(info.eef, P0, atol=1e-15)


def test_relative_velocity_uses_the_partial_jacobian_and_interpolated_human_velocity(ctrl):
    rng = np.random.default_rng(5)
    H = np.vstack([forearm(0.2), forearm(0.5)])
    V = rng.normal(0, 0.3, (2, 2, 3))
    qd = rng.normal(0, 0.3, 7)
    ctrl.reset()
    _, info = ctrl.step(HOME, qd, P0, H, V)
    T = sc.kinematics.link_frames(M, HOME)[info.link - 1]
    J = sc.kinematics.jacobian(M, HOME, link=info.link, point=T[:3, :3].T @ (info.r1 - T[:3, 3]))
    np.testing.assert_allclose(info.v_robot, J[:3] @ qd, atol=1e-14)
    h = H[info.human_capsule]
    t = (info.r2 - h[:3]) @ (h[3:6] - h[:3]) / np.sum((h[3:6] - h[:3]) ** 2)
    assert info.human_t == pytest.approx(np.clip(t, 0, 1))
    v_h = (1 - info.human_t) * V[info.human_capsule, 0] + info.human_t * V[info.human_capsule, 1]
    np.testing.assert_allclose(info.v_human, v_h, atol=1e-15)
    assert info.v_rel == pytest.approx((J[:3] @ qd - v_h) @ info.s, abs=1e-14)
    # a capsule moving towards the robot: negative relative velocity
    V2 = np.zeros((1, 2, 3))
    V2[0, :, 1] = -0.5  # the forearm at y = 0.2 moves towards the wrist at y = 0
    ctrl.reset()
    _, info = ctrl.step(HOME, np.zeros(7), P0, forearm(0.2), V2)
    assert info.v_rel == pytest.approx(0.5 * info.s[1], rel=1e-12) and info.s[1] < -0.9 and info.v_rel < 0


def test_no_human_capsules_is_pure_tracking(ctrl):
    ctrl.reset()
    goal = P0 + [0.05, -0.04, 0.03]
    q, qd = HOME.copy(), np.zeros(7)
    for human in ([], np.zeros((0, 7))):
        _, info = ctrl.step(q, qd, goal, human)
        assert info.d_min == np.inf and info.beta == 1.0 and info.v_rep == 0.0 and info.robot_capsule == -1
    for _ in range(3000):
        qd, info = ctrl.step(q, qd, goal, np.zeros((0, 7)))
        q = q + qd * CFG.dt
    assert np.linalg.norm(info.error) < 1e-3


def test_lists_and_readonly_arrays_are_accepted(ctrl):
    H = forearm(0.25)
    H.flags.writeable = False
    ctrl.reset()
    a, _ = ctrl.step(list(HOME), [0.0] * 7, list(P0), H.tolist(), np.zeros((1, 2, 3)).tolist())
    ctrl.reset()
    b, _ = ctrl.step(HOME, np.zeros(7), P0, H)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "kwargs,error,match",
    [
        ({"q": np.zeros(6)}, InputShapeError, r"q must have shape \(7,\) for this 7-joint model, got \(6,\)"),
        ({"qd": np.zeros(8)}, InputShapeError, r"qd must have shape \(7,\)"),
        ({"goal": np.zeros(2)}, InputShapeError, "goal"),
        ({"human": np.zeros((2, 6))}, InputShapeError, r"human must have shape \(any, 7\) \(capsule table"),
        ({"human": np.zeros(7)}, InputShapeError, r"human must be a capsule table of shape \(k, 7\)"),
        ({"human_velocity": np.zeros((1, 3))}, InputShapeError, "human_velocity"),
        ({"human_velocity": np.zeros((2, 2, 3))}, InputShapeError, r"human_velocity must have shape \(1, 2, 3\)"),
        ({"human": np.zeros((17, 7))}, InputShapeError, "17 human capsules exceed this controller's capacity of 16"),
        ({"human": np.array([[0, 0, 0, 1, 0, 0, -0.1]])}, InputValueError, r"radii \(column 6\) \[m\] must be >= 0"),
        ({"human": np.array([[0, 0, np.nan, 1, 0, 0, 0.1]])}, NonFiniteError, "human"),
        ({"human_velocity": np.full((1, 2, 3), np.inf)}, NonFiniteError, "human_velocity"),
        ({"human_velocity": np.full((1, 2, 3), 1e300)}, NonFiniteError, "human_velocity holds values beyond"),
        ({"qd": np.full(7, 1e300)}, NonFiniteError, "qd holds values beyond"),
        ({"q": np.full(7, np.nan)}, NonFiniteError, "q holds"),
        ({"goal": [0.0, np.nan, 0.0]}, NonFiniteError, "goal"),
        ({"human": "torso"}, InputTypeError, "human"),
        ({"q": ["a"] * 7}, InputTypeError, "q"),
    ],
)
def test_bad_inputs_raise_typed_errors_and_leave_the_state(ctrl, kwargs, error, match):
    ctrl.reset()
    ctrl.step(HOME, np.zeros(7), P0, forearm(0.2))
    gamma, t = ctrl.gamma, ctrl.time_since_switch
    args = {"q": HOME, "qd": np.zeros(7), "goal": P0, "human": forearm(0.2), "human_velocity": None}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        ctrl.step(args["q"], args["qd"], args["goal"], args["human"], args["human_velocity"])
    assert ctrl.gamma == gamma and ctrl.time_since_switch == t


def test_constructor_checks():
    with pytest.raises(ModelError, match="capsules"):
        AvoidanceController(
            sc.robots.RobotModel.from_dh([0.0], [0.0], [0.3], [1.0], [[0, 0, 0]], [np.eye(3) * 0.01], capsules=())
        )
    with pytest.raises(InputTypeError):
        AvoidanceController(M, config={"kp": 1.0})
    with pytest.raises(ConfigurationError, match="limit_zone"):
        AvoidanceController(M, AvoidanceConfig(limit_zone=1e-3))
    with pytest.raises(ConfigurationError, match="max_human_capsules"):
        AvoidanceController(M, max_human_capsules=0)
    c = AvoidanceController(M, max_human_capsules=32)
    c.step(HOME, np.zeros(7), P0, np.tile(forearm(0.3), (32, 1)))


# ------------------------------------------------------------------------------------- behaviour
def simulate(active=True, approach=True, seconds=2.0, cfg=CFG):
    """Robot holding its TCP at home; a forearm beside the wrist, approaching at 0.3 m/s or still."""
    c = AvoidanceController(M, cfg)
    q, qd = HOME.copy(), np.zeros(7)
    y0 = 0.45 if approach else 0.2
    d = []
    for k in range(int(seconds / cfg.dt)):
        t = k * cfg.dt
        y = max(y0 - 0.3 * t, 0.13) if approach else y0
        V = np.zeros((1, 2, 3))
        V[0, :, 1] = -0.3 if approach and y > 0.13 else 0.0
        qd, info = c.step(q, qd, P0, forearm(y), V, active=active)
        d.append(info.d_min)
        q = q + qd * cfg.dt
    return np.array(d), q


def test_robot_moves_away_from_a_capsule_inside_the_zone():
    d, q = simulate(approach=False)
    assert d[0] == pytest.approx(0.075)
    assert d[-1] > d[0] + 0.03  # repelled by more than 3 cm
    assert np.all(np.diff(d[50:]) >= -1e-12)  # and the distance only grows once gamma has ramped up
    assert np.linalg.norm(sc.kinematics.tcp_pose(M, q)[:3, 3] - P0) < 0.1  # the EEF stays near its goal


def test_robot_keeps_clear_of_an_approaching_capsule():
    d_on, _ = simulate(active=True)
    d_off, _ = simulate(active=False)
    assert d_off.min() == pytest.approx(0.005, abs=1e-9)  # without avoidance the forearm reaches 5 mm
    assert d_on.min() > CFG.d_cr + 0.04  # with it, the robot stays well outside the critical distance


robot_q = st.lists(st.floats(-1.02, 1.02), min_size=7, max_size=7)


@settings(max_examples=150, deadline=None)
@given(
    robot_q, st.lists(st.floats(-3, 3), min_size=7, max_size=7), st.integers(0, 7), st.integers(0, 2**31), st.booleans()
)
def test_limits_are_never_violated(qf, vf, k, seed, active):
    c = AvoidanceController(M)
    c.reset(active=active)
    rng = np.random.default_rng(seed)
    q = np.array(qf) * M.q_max
    qd = np.array(vf) * M.qd_max
    tcp = sc.kinematics.tcp_pose(M, q)[:3, 3]
    for _ in range(5):
        H = np.column_stack(
            [tcp + rng.normal(0, 0.3, (k, 3)), tcp + rng.normal(0, 0.3, (k, 3)), rng.uniform(0.0, 0.2, k)]
        )
        goal = tcp + rng.normal(0, 1.0, 3)  # far goals too: large attraction
        cmd, _info = c.step(q, qd, goal, H, rng.normal(0, 2.0, (k, 2, 3)), active=active)
        assert np.all(np.isfinite(cmd))
        assert np.all(np.abs(cmd) <= M.qd_max * (1 + 1e-12))
        J = sc.kinematics.jacobian(M, q)[:3]
        assert np.linalg.norm(J @ cmd) <= CFG.v_max * (1 + 1e-9)
        nxt = q + cmd * CFG.dt
        inside = (q >= M.q_min) & (q <= M.q_max)
        assert np.all(nxt[inside] <= M.q_max[inside]) and np.all(nxt[inside] >= M.q_min[inside])
        assert np.all(cmd[q > M.q_max] <= 0) and np.all(cmd[q < M.q_min] >= 0)
        q, qd = nxt, cmd


def test_joints_slow_down_and_stop_at_their_limits():
    c = AvoidanceController(M)
    q = HOME.copy()
    q[0] = M.q_max[0] - 0.3
    goal = sc.kinematics.tcp_pose(M, np.r_[M.q_max[0] + 0.5, q[1:]])[:3, 3]  # only reachable beyond the limit
    qd = np.zeros(7)
    seen = False
    for _ in range(4000):
        qd, info = c.step(q, qd, goal, np.zeros((0, 7)))
        seen |= info.limited_position
        q = q + qd * CFG.dt
        assert q[0] <= M.q_max[0] - CFG.limit_margin
    # it went into the slow-down zone and stopped in it, never past the limit less the servo-lag margin
    assert seen and 0.0 <= (M.q_max[0] - CFG.limit_margin) - q[0] < CFG.limit_zone
    assert CFG.limit_margin == 0.05


def test_limit_margin_is_checked_and_zero_restores_the_bare_limits():
    with pytest.raises(ConfigurationError, match="limit_margin"):
        AvoidanceController(M, AvoidanceConfig(limit_margin=2.5))
    with pytest.raises(ConfigurationError, match="limit_margin"):
        AvoidanceConfig(limit_margin=-0.01)
    c = AvoidanceController(M, AvoidanceConfig(limit_margin=0.0))
    q = HOME.copy()
    q[0] = M.q_max[0] - 0.02  # inside the default margin, not past the bare limit
    goal = sc.kinematics.tcp_pose(M, np.r_[M.q_max[0] + 0.5, q[1:]])[:3, 3]
    cmd, _ = c.step(q, np.zeros(7), goal, np.zeros((0, 7)))
    assert cmd[0] > 0.0  # no margin: it may still go on towards q_max
    cmd, _ = AvoidanceController(M).step(q, np.zeros(7), goal, np.zeros((0, 7)))
    assert cmd[0] <= 0.0  # the default margin: it moves back inside


# ------------------------------------------------------------------------------------ continuity
def switch_run(direction, cfg=CFG, k_switch=300, n=600, fresh=False):
    """Commands and records with the coworker close (d_min about 0.12 m, approaching at 5 cm/s).

    ``direction`` "on": avoidance off (path tracking) until k_switch, then on; "off": the reverse;
    ``fresh``: ``reset(active=True)`` at the start next to the coworker, robot at rest.
    """
    c = AvoidanceController(M, cfg)
    c.reset(active=fresh or direction != "on")
    q, qd = HOME.copy(), np.zeros(7)
    cmds, rows = [], []
    for k in range(n):
        t = k * cfg.dt
        goal = P0 + [0.0, 0.0, -0.05 * t]  # the path: straight down at 5 cm/s
        H = forearm(0.25 - 0.05 * t)
        V = np.zeros((1, 2, 3))
        V[0, :, 1] = -0.05
        act = True if fresh else (k >= k_switch) == (direction == "on")
        qd, info = c.step(q, qd, goal, H, V, active=act)
        cmds.append(qd.copy())
        rows.append(info.copy())
        q = q + qd * cfg.dt
    return np.array(cmds), rows


def gamma_sensitivity(info, q):
    """w = d qd / d gamma = DLS(J_cp) v_rep s - (1 - beta) DLS(J_e) (psi_p + psi_i) (limits inactive)."""
    T = sc.kinematics.link_frames(M, q)[info.link - 1]
    J_cp = sc.kinematics.jacobian(M, q, link=info.link, point=T[:3, :3].T @ (info.r1 - T[:3, 3]))[:3]
    J_e = sc.kinematics.jacobian(M, q)[:3]
    psi = -CFG.kp * info.error + info.psi_i
    return (
        sc.kinematics.dls(J_cp, CFG.damping) @ (info.v_rep * info.s)
        - (1 - info.beta) * sc.kinematics.dls(J_e, CFG.damping) @ psi
    )


@pytest.mark.parametrize("direction", ["on", "off", "fresh"])
def test_switching_with_the_coworker_close_gives_no_jump(direction):
    """Bound checked, per cycle after the switch:

    ``|qd[k+1] - qd[k]|_inf <= (1 - exp(-dt / tau)) max_k |w_k|_inf + 2 max |qd[k+1] - qd[k]|_inf at fixed gamma``

    with w = d qd / d gamma (see ``gamma_sensitivity``): gamma moves by at most 1 - exp(-dt/tau)
    per cycle, the rest of the command changes as it does without a switch (measured before the
    switch, or after gamma has settled for the fresh activation). Without reshaping
    (tau -> 0) the same switch jumps by |w|, which the test shows to be over 30 times larger.
    """
    fresh = direction == "fresh"
    k0 = 0 if fresh else 300
    cmds, rows = switch_run("on" if fresh else direction, fresh=fresh)
    jumps = np.abs(np.diff(np.vstack([np.zeros(7), cmds]), axis=0)).max(axis=1)  # jumps[k] = |qd[k] - qd[k-1]|
    assert all(r.limited == 0 for r in rows) and 0.08 < rows[k0].d_min < 0.15 and rows[k0].in_safety_zone
    q = HOME.copy()
    qs = []
    for c_ in cmds:
        qs.append(q.copy())
        q = q + c_ * CFG.dt
    window = range(k0, k0 + 200)
    w_max = max(np.abs(gamma_sensitivity(rows[k], qs[k])).max() for k in window)
    # the per-cycle change at (almost) constant gamma: before the switch, or once settled (gamma > 0.98)
    smooth = jumps[400:600].max() if fresh else jumps[k0 - 100 : k0].max()
    bound = max_step_change(CFG.dt, CFG.tau) * w_max + 2 * smooth
    assert jumps[k0 : k0 + 200].max() <= bound
    if fresh:
        assert jumps[0] == 0.0  # the first command of a fresh activation at the goal is zero
    gammas = [r.gamma for r in rows[k0 : k0 + 200]]
    assert np.max(np.abs(np.diff(gammas))) <= max_step_change(CFG.dt, CFG.tau) + 1e-15
    # the same switch without reshaping (tau = 1e-5 s) jumps by about |w|
    cmds_hard, _ = switch_run("on" if fresh else direction, cfg=AvoidanceConfig(a_max=1e4), fresh=fresh)
    hard = np.abs(np.diff(np.vstack([np.zeros(7), cmds_hard]), axis=0)).max(axis=1)[k0 : k0 + 5].max()
    w_switch = np.abs(gamma_sensitivity(rows[k0], qs[k0])).max()
    assert hard > 30 * jumps[k0 : k0 + 200].max() and hard > 0.5 * w_switch
