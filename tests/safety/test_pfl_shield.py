"""The PFL shield lets a contact happen only below the body region's transient limit, never at the head."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot import geometry
from safecobot.errors import ConfigurationError, InputShapeError, NonFiniteError
from safecobot.kinematics import capsule_table
from safecobot.robots.iiwa import HOME, iiwa14
from safecobot.safety import (
    SafetyShield,
    braking_trajectory,
    capsule_pair_limits,
    capsule_speeds,
    reachable_occupancy,
    table_zones,
)
from safecobot.safety.pfl_shield import PflConfig, PflShield, PflShieldInfo, smallest_head_start
from safecobot.safety.shield import MODES

MODEL = iiwa14()
DT = 0.01
FORWARD = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0])  # joint 2 leans the arm towards +x


def _coworker(fx, fy=0.2, fz=1.0):
    """A tracked upper body (torso, left upper arm and forearm, right arm) 1.2 m in front of the
    robot, the left forearm reaching towards (fx, fy, fz)."""
    return np.array(
        [
            [1.2, 0.0, 0.9, 1.2, 0.0, 1.5, 0.15],
            [1.2, 0.2, 1.4, 1.1, 0.25, 1.1, 0.05],
            [1.1, 0.25, 1.1, fx, fy, fz, 0.04],
            [1.2, -0.2, 1.4, 1.2, -0.25, 1.1, 0.05],
            [1.2, -0.25, 1.1, 1.2, -0.25, 0.8, 0.04],
        ]
    )


def _reached_pairs(shield, q, cmd, human, tracked, latency, instants=80):
    """Oracle: pairs (robot capsule, coworker capsule) that meet, densely in time, with the robot
    on one cycle of ``cmd`` and then its braking, the coworker's occupancy at the same instant."""
    cfg = shield.config
    q1 = q + DT * cmd
    plan = braking_trajectory(MODEL, q1, cmd, cfg.braking)
    speed, margin = capsule_speeds(human.shape[0], tracked, cfg.occupancy)
    hit = np.zeros((MODEL.capsule_pack.shape[0], human.shape[0]), dtype=bool)
    for tau in np.linspace(0.0, DT + plan.stop_time, instants):
        qt = q + tau * cmd if tau <= DT else q1 + plan.path_position(tau - DT) * cmd
        occ = reachable_occupancy(human, speed, margin, [latency + tau])[0]
        hit |= geometry.pairwise_packed(capsule_table(MODEL, qt), occ).distances <= 0.0
    return hit, plan.stop_time


def _closing_rates(q, cmd, human, h=1e-6):
    """Oracle: the robot's approach speed towards each coworker capsule, minus the time derivative
    of their distance along ``cmd`` (the coworker held still; the envelope theorem)."""
    ahead = geometry.pairwise_packed(capsule_table(MODEL, q + h * cmd), human).distances.copy()
    behind = geometry.pairwise_packed(capsule_table(MODEL, q - h * cmd), human).distances
    return -(ahead - behind) / (2.0 * h)


def test_ssm_decides_alone_while_separation_holds():
    shield = PflShield(MODEL, dt=DT)
    cmd, info = shield.step(HOME, np.zeros(7), FORWARD, _coworker(2.0, fz=1.2) + [3, 0, 0, 3, 0, 0, 0], 5, 0.05)
    assert isinstance(info, PflShieldInfo)
    assert np.array_equal(cmd, FORWARD) and info.mode == "free" and info.alpha == 1.0
    assert not info.pfl.checked and not info.pfl.applied


def test_a_forearm_within_reach_lets_the_robot_move_on_below_its_limit():
    """Where SSM stops, a forearm contact at a limited speed may continue (the human's own speed
    towards the robot taken as 0 here: with the default ISO 13855 2 m/s no contact can pass)."""
    human = _coworker(0.7)
    ssm_cmd, ssm = SafetyShield(MODEL, dt=DT).step(HOME, np.zeros(7), FORWARD, human, 5, 0.05)
    shield = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=0.0))
    cmd, info = shield.step(HOME, np.zeros(7), FORWARD, human, 5, 0.05)
    assert ssm.alpha < 1.0
    assert info.pfl.applied and info.alpha > ssm.alpha and info.mode in MODES
    assert np.allclose(cmd, info.alpha * FORWARD)
    assert info.pfl.region == "lower_arms_wrists" and 1.0 < info.pfl.limit < 1.5
    assert info.pfl.speed <= info.pfl.limit
    # with the assumed reaching speed the forearm contact alone exceeds its limit: SSM stands
    cmd2, info2 = PflShield(MODEL, dt=DT).step(HOME, np.zeros(7), FORWARD, human, 5, 0.05)
    assert not info2.pfl.applied and np.array_equal(cmd2, ssm_cmd) and info2.mode == ssm.mode


@settings(max_examples=20, deadline=None)
@given(
    st.floats(0.3, 1.0),
    st.floats(-0.4, 0.4),
    st.floats(0.6, 1.4),
    st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    st.sampled_from([0.0, 0.2, 0.5]),
)
def test_a_passed_command_meets_every_reachable_capsule_below_its_limit(fx, fy, fz, vf, v_h):
    """Property: with any command the PFL shield lets through, every pair that can meet within the
    stopping horizon (dense in time) closes no faster than the limit of the region it presents."""
    shield = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=v_h))
    human = _coworker(fx, fy, fz)
    nominal = np.asarray(vf) * MODEL.qd_max * 0.5
    q = HOME.copy()
    cmd, info = shield.step(q, np.zeros(7), nominal, human, 5, 0.05)
    assert info.mode in MODES and np.all(np.isfinite(cmd))
    if not info.pfl.applied:
        return
    reached, stop = _reached_pairs(shield, q, cmd, human, 5, 0.05)
    speed, margin = capsule_speeds(5, 5, shield.config.occupancy)
    lim = capsule_pair_limits(
        MODEL, q, human, table_zones(5, 5), shield.head_from, margin=margin + speed * (0.05 + DT + stop)
    )
    closing = np.maximum(_closing_rates(q, cmd, human), 0.0) + v_h
    assert np.all(closing[reached] <= lim.speed[reached] + 1e-6)
    assert np.all(lim.speed[reached] > 0.0)  # no pair within reach presents the head


@pytest.mark.parametrize("tracked", [0, 5])
def test_a_contact_at_head_height_never_passes(tracked):
    """The robot's capsules around a coworker's head (an untracked person; a tracked torso topped
    at the TCP's height): whatever the human's speed, PFL never lets the command through."""
    tcp_z = capsule_table(MODEL, HOME)[:, 5].max()
    if tracked:
        human = _coworker(1.0, fz=1.0)
        human[0] = [0.35, 0.0, tcp_z - 0.6, 0.35, 0.0, tcp_z, 0.15]
    else:
        human = np.array([[0.35, 0.0, 0.0, 0.35, 0.0, tcp_z, 0.15]])
    for v_h in (0.0, 0.5):
        shield = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=v_h))
        ssm_cmd, ssm = SafetyShield(MODEL, dt=DT).step(HOME, np.zeros(7), FORWARD, human, tracked, 0.05)
        cmd, info = shield.step(HOME, np.zeros(7), FORWARD, human, tracked, 0.05)
        assert info.pfl.checked and not info.pfl.applied
        assert info.pfl.limit == 0.0 and info.pfl.region in ("skull_forehead", "face")
        assert np.array_equal(cmd, ssm_cmd) and info.mode == ssm.mode


def test_braking_after_a_pfl_motion_starts_from_the_measured_speed():
    """A PFL-approved motion, then a head within reach: the robot brakes from its speed (no jump
    to zero) and comes to rest."""
    shield = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=0.0))
    cmd, info = shield.step(HOME, np.zeros(7), FORWARD, _coworker(0.7), 5, 0.05)
    assert info.pfl.applied
    q, qd = HOME + DT * cmd, cmd.copy()
    head = np.array([[0.35, 0.0, 0.0, 0.35, 0.0, 1.3, 0.15]])
    speeds = []
    for _ in range(80):
        qd_next, info = shield.step(q, qd, FORWARD, head, 0, 0.05)
        assert info.mode in ("braking", "stopped") and not info.pfl.applied
        speeds.append(float(np.max(np.abs(qd_next))))
        q, qd = q + DT * qd_next, qd_next.copy()
    assert speeds[0] > 0.5 * float(np.max(np.abs(cmd)))  # continues from the speed it had
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))
    assert speeds[-1] == 0.0 and info.mode == "stopped"


def test_bad_settings_and_inputs_are_refused():
    with pytest.raises(ConfigurationError, match="payload"):
        PflConfig(payload=-1.0)
    with pytest.raises(ConfigurationError, match="human_speed"):
        PflConfig(human_speed=-0.1)
    with pytest.raises(ConfigurationError, match="contact_area"):
        PflConfig(contact_area=0.0)
    with pytest.raises(ConfigurationError, match="pfl must be a PflConfig"):
        PflShield(MODEL, dt=DT, pfl="fast")  # type: ignore[arg-type]
    shield = PflShield(MODEL, dt=DT)
    with pytest.raises(NonFiniteError):
        shield.step(HOME, np.zeros(7), np.full(7, np.nan), _coworker(0.7), 5, 0.05)
    with pytest.raises(InputShapeError):
        shield.step(HOME, np.zeros(7), FORWARD, np.zeros((2, 6)), 0, 0.05)
    assert 0.3 < smallest_head_start() < 0.4


def test_the_reference_ssm_decision_gives_the_same_pfl_step():
    human = _coworker(0.7)
    fast = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=0.0))
    slow = PflShield(MODEL, dt=DT, pfl=PflConfig(human_speed=0.0))
    assert isinstance(fast, SafetyShield)  # the cell loop takes either shield
    cmd, info = fast.step(HOME, np.zeros(7), FORWARD, human, 5, 0.05)
    cmd_ref, info_ref = slow.step(HOME, np.zeros(7), FORWARD, human, 5, 0.05, reference=True)
    assert np.array_equal(cmd, cmd_ref) and info.pfl == info_ref.pfl and info.mode == info_ref.mode
