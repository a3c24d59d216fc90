"""The shield lets a command through only if the robot can still stop clear of the coworker."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot import geometry
from safecobot.errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError
from safecobot.kinematics import capsule_table
from safecobot.robots.iiwa import HOME, iiwa14
from safecobot.safety import (
    BrakingConfig,
    OccupancyConfig,
    SafetyShield,
    ShieldConfig,
    braking_trajectory,
    capsule_speeds,
    reachable_occupancy,
)

MODEL = iiwa14()
DT = 0.01
FORWARD = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0])  # joint 2 leans the arm towards +x


def _person(x, y=0.0, r=0.2):
    """An untracked person standing at (x, y): a vertical capsule 0..1.7 m."""
    return np.array([[x, y, 0.0, x, y, 1.7, r]])


def _continuous_clearance(shield, q, cmd, human, tracked, latency, instants=120):
    """Oracle: the smallest distance, densely in time, of the robot (one cycle of ``cmd`` then the
    braking from there, evaluated in closed form) to the occupancy at the same instant."""
    cfg = shield.config
    q1 = q + DT * cmd
    plan = braking_trajectory(MODEL, q1, cmd, cfg.braking)
    speed, margin = capsule_speeds(human.shape[0], tracked, cfg.occupancy)
    worst = np.inf
    for tau in np.linspace(0.0, DT + plan.stop_time, instants):
        qt = q + tau * cmd if tau <= DT else q1 + plan.path_position(tau - DT) * cmd
        occ = reachable_occupancy(human, speed, margin, [latency + tau])[0]
        worst = min(worst, geometry.pairwise_packed(capsule_table(MODEL, qt), occ).distance)
    return worst


def test_a_distant_coworker_leaves_the_command_untouched():
    shield = SafetyShield(MODEL, dt=DT)
    cmd, info = shield.step(HOME, np.zeros(7), FORWARD, _person(4.0), 0, 0.1)
    assert np.array_equal(cmd, FORWARD)
    assert info.mode == "free" and info.alpha == 1.0 and info.verified and info.d_min > 0
    assert info.latency == 0.1 and info.human_speed == 1.6 and info.stop_time > 0


def test_a_closer_coworker_scales_then_stops_the_robot():
    shield = SafetyShield(MODEL, dt=DT)
    alphas = []
    for x in (4.0, 2.2, 2.0, 1.9, 1.85, 1.0):
        cmd, info = shield.step(HOME, np.zeros(7), FORWARD, _person(x), 0, 0.1)
        assert np.allclose(cmd, info.alpha * FORWARD)
        alphas.append(info.alpha)
    assert alphas[0] == 1.0 and alphas[-1] == 0.0
    assert all(b <= a for a, b in itertools.pairwise(alphas))
    assert any(0.0 < a < 1.0 for a in alphas)  # scaled, not bang-bang


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.floats(0.6, 2.5),
    st.floats(-np.pi, np.pi),
    st.floats(0.0, 0.2),
)
def test_an_approved_command_can_always_still_stop_clear(qf, vf, dist, bearing, latency):
    """Property: after any approved (verified) command, the braking from the state it leads to
    stays clear of the occupancy at every instant, not only at the samples."""
    shield = SafetyShield(MODEL, dt=DT)
    q = HOME + 0.6 * np.asarray(qf)
    qd_nom = 0.8 * MODEL.qd_max * np.asarray(vf)
    human = _person(dist * np.cos(bearing), dist * np.sin(bearing))
    cmd, info = shield.step(q, np.zeros(7), qd_nom, human, 0, latency)
    assert np.isfinite(cmd).all() and np.isfinite(info.alpha)
    if info.verified:
        assert info.mode in ("free", "scaled", "stopped")
        assert _continuous_clearance(shield, q, cmd, human, 0, latency) > 0.0


def test_a_command_above_the_speed_limits_is_scaled_into_them():
    too_fast = 2.0 * MODEL.qd_max * np.array([0, 1, 0, 0, 0, 0, 0])
    cmd, info = SafetyShield(MODEL, dt=DT).step(HOME, np.zeros(7), too_fast, _person(4.0), 0, 0.1)
    assert info.mode == "scaled" and 0.45 < info.alpha <= 0.5 and abs(cmd[1]) <= MODEL.qd_max[1]


def test_moving_away_is_never_slowed():
    shield = SafetyShield(MODEL, dt=DT)
    back = -FORWARD
    cmd, info = shield.step(HOME, np.zeros(7), back, _person(1.3), 0, 0.1)
    assert info.retreating and info.mode == "free" and np.array_equal(cmd, back)
    # a retreat faster than the joints may move is scaled into the limits, not let through
    cmd, info = shield.step(HOME, np.zeros(7), 3.0 * MODEL.qd_max[1] * back, _person(4.0), 0, 0.1)
    assert not info.retreating and abs(cmd[1]) <= MODEL.qd_max[1]
    # the same speed towards the coworker is stopped
    cmd, info = shield.step(HOME, np.zeros(7), FORWARD, _person(1.3), 0, 0.1)
    assert not info.retreating and info.alpha == 0.0


def test_when_even_standing_still_fails_the_robot_follows_its_braking_trajectory():
    shield = SafetyShield(MODEL, dt=DT)
    q, qd = HOME.copy(), FORWARD.copy()
    plan = braking_trajectory(MODEL, q, qd)
    modes = []
    for _ in range(60):
        cmd, info = shield.step(q, qd, FORWARD, _person(1.0), 0, 0.1)
        modes.append(info.mode)
        if info.mode == "braking":
            ratio = cmd[1] / FORWARD[1]
            assert 0.0 < ratio < 1.0 and np.allclose(cmd, ratio * FORWARD)  # on the path
        q, qd = q + DT * cmd, cmd
    assert modes[0] == "braking" and modes[-1] == "stopped"
    assert modes.count("braking") == pytest.approx(plan.stop_time / DT, abs=1.0)
    # it landed where the braking trajectory stops
    assert np.allclose(q, plan.q[-1], atol=1e-9)


def test_a_robot_that_lags_its_braking_command_still_stops_on_schedule():
    shield = SafetyShield(MODEL, dt=DT)
    q, qd = HOME.copy(), FORWARD.copy()
    plan = braking_trajectory(MODEL, q, qd)
    modes = []
    while "stopped" not in modes and len(modes) < 100:
        cmd, info = shield.step(q, qd, FORWARD, _person(1.0), 0, 0.1)
        modes.append(info.mode)
        q, qd = q + DT * 0.9 * cmd, 0.9 * cmd  # tracks only 90 % of the command
    assert len(modes) == pytest.approx(plan.stop_time / DT + 1, abs=1.0)


def test_stale_perception_stops_the_robot():
    """The age of the perception enters the occupancy: data 5 s old leaves no motion safe."""
    shield = SafetyShield(MODEL, dt=DT)
    _, fresh = shield.step(HOME, np.zeros(7), FORWARD, _person(3.0), 0, 0.05)
    cmd, stale = shield.step(HOME, np.zeros(7), FORWARD, _person(3.0), 0, 5.0)
    assert fresh.mode == "free" and stale.mode == "stopped" and not cmd.any()


def _chase(v_true, bearing=0.17, cycles=300, latency_cycles=5):
    """Closed loop: the robot leans towards a person who walks straight at its closest point.

    The shield sees the person ``latency_cycles`` cycles late and assumes 1.6 m/s with small
    margins; the person really moves at ``v_true`` and stops on touching. Returns (touches of a
    moving robot, smallest true distance, largest robot speed) [-, m, m/s].
    """
    occ = OccupancyConfig(other_speed=1.6, position_uncertainty=0.02, other_intrusion=0.0)
    shield = SafetyShield(MODEL, ShieldConfig(occupancy=occ), dt=DT)
    latency = latency_cycles * DT
    q, qd = HOME.copy(), np.zeros(7)
    human = _person(2.43 * np.cos(bearing), 2.43 * np.sin(bearing), 0.15)
    seen = [human.copy()] * (latency_cycles + 1)
    touches, closest, fastest = 0, np.inf, 0.0
    for _ in range(cycles):
        cmd, _info = shield.step(q, qd, FORWARD, seen[0], 0, latency)
        before = capsule_table(MODEL, q)
        q, qd = q + DT * cmd, cmd.copy()
        robot = capsule_table(MODEL, q)
        speed = float(np.max(np.linalg.norm((robot - before)[:, :6].reshape(-1, 3), axis=1))) / DT
        fastest = max(fastest, speed)
        # the person moves horizontally towards the robot's closest point, never into it
        res = geometry.pairwise_packed(robot, human)
        direction = res.point_a[:2] - human[0, :2]
        norm = float(np.linalg.norm(direction))
        if norm > 0.0 and res.distance > 0.0:
            human[0, [0, 3]] += min(v_true * DT, res.distance) * direction[0] / norm
            human[0, [1, 4]] += min(v_true * DT, res.distance) * direction[1] / norm
        d = geometry.pairwise_packed(robot, human).distance
        closest = min(closest, d)
        if d <= 1e-6 and speed > 0.01:
            touches += 1
        seen = seen[1:] + [human.copy()]
    return touches, closest, fastest


@pytest.mark.parametrize("bearing", [0.17, 0.9, -0.6])
def test_a_coworker_at_the_assumed_speed_never_touches_a_moving_robot(bearing):
    touches, closest, fastest = _chase(1.6, bearing)
    assert fastest > 0.1  # the robot did move
    assert closest < 1e-3  # and the coworker did reach it (at rest)
    assert touches == 0


def test_a_coworker_faster_than_assumed_can_touch_a_moving_robot():
    touches, _closest, _fastest = _chase(5.0)
    assert touches > 0


def test_bad_settings_name_the_parameter():
    with pytest.raises(ConfigurationError, match="other_speed"):
        ShieldConfig(occupancy=OccupancyConfig(other_speed=-1.0))
    with pytest.raises(ConfigurationError, match="stop_time"):
        ShieldConfig(braking=BrakingConfig(stop_time=0.0))  # zero deceleration time
    with pytest.raises(ConfigurationError, match="samples"):
        ShieldConfig(braking=BrakingConfig(samples=1))
    with pytest.raises(ConfigurationError, match="iterations"):
        ShieldConfig(iterations=0)
    with pytest.raises(ConfigurationError, match="dt"):
        SafetyShield(MODEL, dt=0.0)
    with pytest.raises(ConfigurationError, match="a_max"):
        SafetyShield(MODEL, ShieldConfig(braking=BrakingConfig(a_max=(1.0,))))


def test_bad_inputs_are_typed_errors_and_nothing_non_finite_comes_out():
    shield = SafetyShield(MODEL, dt=DT)
    z = np.zeros(7)
    with pytest.raises(NonFiniteError):
        shield.step(HOME, z, [np.nan] * 7, _person(2.0), 0, 0.1)
    with pytest.raises(NonFiniteError):
        shield.step(HOME, z, z, _person(np.inf), 0, 0.1)
    with pytest.raises(InputShapeError):
        shield.step(HOME, z, z, np.zeros((1, 6)), 0, 0.1)
    with pytest.raises(InputValueError, match="tracked"):
        shield.step(HOME, z, z, _person(2.0), 3, 0.1)
    with pytest.raises(InputValueError, match="latency"):
        shield.step(HOME, z, z, _person(2.0), 0, -0.1)
    with pytest.raises(NonFiniteError, match="qd"):
        shield.step(HOME, np.full(7, np.nan), z, _person(2.0), 0, 0.1)
    with pytest.raises(NonFiniteError, match="latency"):
        shield.step(HOME, z, z, _person(2.0), 0, np.inf)
    with pytest.raises(InputValueError, match="radii"):
        shield.step(HOME, z, z, _person(2.0, r=-0.1), 0, 0.1)
    with pytest.raises(InputValueError, match="at least one"):
        shield.step(HOME, z, z, np.zeros((0, 7)), 0, 0.1)
    out = np.empty(7)
    cmd, info = shield.step(HOME, z, FORWARD, _person(0.5), 0, 0.1, out=out)
    assert cmd is out and np.isfinite(cmd).all() and info.mode == "stopped"


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.floats(0.5, 3.0),
    st.floats(-np.pi, np.pi),
    st.floats(0.0, 0.2),
    st.sampled_from([0, 5]),
)
def test_the_compiled_decision_equals_the_python_reference(qf, vf, dist, bearing, latency, tracked):
    q = HOME + 0.6 * np.asarray(qf)
    qd_nom = 0.8 * MODEL.qd_max * np.asarray(vf)
    x, y = dist * np.cos(bearing), dist * np.sin(bearing)
    human = _person(x, y)
    if tracked:  # a torso and four arm capsules of a tracked coworker, plus one untracked person
        arms = [[x, y, 1.4, x + 0.1, y + 0.2, 1.2, 0.05]] * 4
        human = np.vstack([[x, y, 0.9, x, y, 1.5, 0.18], *arms, _person(-x, -y)])
    compiled, info = SafetyShield(MODEL, dt=DT).step(q, np.zeros(7), qd_nom, human, tracked, latency)
    reference, ref = SafetyShield(MODEL, dt=DT).step(q, np.zeros(7), qd_nom, human, tracked, latency, reference=True)
    fields = ("mode", "alpha", "verified", "retreating")
    assert [getattr(info, f) for f in fields] == [getattr(ref, f) for f in fields]
    assert np.allclose(compiled, reference, rtol=0, atol=1e-12)
    assert info.stop_time == pytest.approx(ref.stop_time, abs=1e-12)
    assert info.d_min == pytest.approx(ref.d_min, abs=1e-9)
    if np.isfinite(info.d_min):
        assert info.limiting == ref.limiting


def test_any_layout_of_the_inputs_gives_the_same_command():
    human = _person(1.9, 0.3)
    q = HOME + 0.1
    ref, _ = SafetyShield(MODEL, dt=DT).step(q, np.zeros(7), FORWARD, human, 0, 0.1)
    ro_q, ro_h = q.copy(), human.copy()
    ro_q.flags.writeable = ro_h.flags.writeable = False
    wide = np.zeros((7, 2))
    wide[:, 0] = FORWARD
    for args in (
        (ro_q, np.zeros(7), FORWARD, ro_h),
        (q.tolist(), [0] * 7, wide[:, 0], human.tolist()),
        (q, np.zeros(7), FORWARD.astype(np.float32), np.asfortranarray(human)),
    ):
        cmd, _ = SafetyShield(MODEL, dt=DT).step(*args, 0, 0.1)
        np.testing.assert_allclose(cmd, ref, rtol=0, atol=1e-6)  # float32 rounds the command


def _approach(shield, xs, reference=False):
    """Steps of one shield while a tracked coworker walks in along ``xs`` (the scale search
    starts each cycle from the previous cycle's scale)."""
    infos = []
    for x in xs:
        arms = [[x, 0.1, 1.4, x + 0.1, 0.3, 1.2, 0.05]] * 4
        human = np.vstack([[x, 0.1, 0.9, x, 0.1, 1.5, 0.18], *arms, _person(-x, 0.4)])
        cmd, info = shield.step(HOME, np.zeros(7), FORWARD, human, 5, 0.1, reference=reference)
        infos.append((cmd.copy(), info))
    return infos


XS = [3.0, 1.62, 1.6, 1.58, 1.56, 1.55, 1.53, 1.5, 1.56, 1.62, 1.47, 1.43, 1.4, 1.36, 1.3, 1.5, 3.0]


def test_the_warm_started_scale_search_equals_the_python_reference_cycle_after_cycle():
    compiled = _approach(SafetyShield(MODEL, dt=DT), XS)
    reference = _approach(SafetyShield(MODEL, dt=DT), XS, reference=True)
    modes = set()
    for (c, info), (r, ref) in zip(compiled, reference, strict=True):
        assert (info.mode, info.alpha, info.verified) == (ref.mode, ref.alpha, ref.verified)
        assert np.allclose(c, r, rtol=0, atol=1e-12) and info.d_min == pytest.approx(ref.d_min, abs=1e-9)
        modes.add(info.mode)
    assert {"free", "scaled", "stopped"} <= modes


def test_the_warm_started_scale_search_finds_the_cold_bisections_scale():
    """Passing is monotone in alpha here: starting from the previous scale changes the cost, not the answer."""
    warm = _approach(SafetyShield(MODEL, dt=DT), XS)
    cold = [_approach(SafetyShield(MODEL, dt=DT), [x])[0] for x in XS]
    assert [i.alpha for _, i in warm] == [i.alpha for _, i in cold]
    assert any(0.0 < i.alpha < 1.0 for _, i in warm)


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.lists(st.floats(0.6, 2.5), min_size=1, max_size=3),
    st.floats(0.6, 2.5),
    st.floats(-np.pi, np.pi),
    st.floats(0.0, 0.2),
)
def test_after_earlier_cycles_an_approved_command_still_stops_clear_and_equals_the_reference(
    qf, vf, before, dist, bearing, latency
):
    """Property: whatever scales the earlier cycles left (the search's starting guess), the
    approved command is clear densely in time and the kernel equals its Python twin."""
    q = HOME + 0.6 * np.asarray(qf)
    qd_nom = 0.8 * MODEL.qd_max * np.asarray(vf)
    compiled, reference = SafetyShield(MODEL, dt=DT), SafetyShield(MODEL, dt=DT)
    for d in [*before, dist]:
        human = _person(d * np.cos(bearing), d * np.sin(bearing))
        cmd, info = compiled.step(q, np.zeros(7), qd_nom, human, 0, latency)
        ref_cmd, ref = reference.step(q, np.zeros(7), qd_nom, human, 0, latency, reference=True)
        assert (info.mode, info.alpha, info.verified) == (ref.mode, ref.alpha, ref.verified)
        assert np.allclose(cmd, ref_cmd, rtol=0, atol=1e-12)
    if info.verified:
        assert _continuous_clearance(compiled, q, cmd, human, 0, latency) > 0.0
