"""Scripted coworker: path, gait, reach, reproducibility and the MuJoCo mocap bodies."""

import math

import mujoco
import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ConfigurationError, InputValueError, NonFiniteError, UnreachablePoseError
from safecobot.perception import body_dimensions
from safecobot.sim.coworker import (
    BODY_NAMES,
    IMU_SITES,
    Coworker,
    HoldForearmOut,
    LowerArm,
    Reach,
    Stand,
    Walk,
    reach_arm_angles,
)
from safecobot.sim.mjcf import load_cell

D = body_dimensions()
SCRIPT = (
    Walk([(1.5, 1.2), (-1.2, 1.2)], speed=1.0),
    Stand(1.0, yaw=-math.pi / 2),
    Reach("left", (-0.75, 0.9, 1.2), 2.0),
    HoldForearmOut("right", 2.0),
    LowerArm("left", 1.0),
)


def test_walk_follows_waypoints_at_speed():
    cw = Coworker(D, [Walk([(1.5, 1.5), (0.0, 1.5)], speed=0.75), Stand(1.0)], seed=1, start=(1.5, 0.0, 0.0), sway=0.0)
    assert cw.duration == pytest.approx(1.5 / 0.75 + 1.5 / 0.75 + 1.0)
    for t, xy in [
        (0.0, (1.5, 0.0)),
        (1.0, (1.5, 0.75)),
        (2.0, (1.5, 1.5)),
        (3.0, (0.75, 1.5)),
        (4.5, (0.0, 1.5)),
        (99.0, (0.0, 1.5)),
    ]:
        s, e, _ = cw.capsules(t)
        np.testing.assert_allclose(s[0, :2], xy, atol=1e-12)
        np.testing.assert_allclose(e[0, :2], xy, atol=1e-12)
    # heading follows the path (after turn_time)
    s, _, _ = cw.capsules(1.0)
    assert s[1, 0] < s[3, 0]  # walking +y: left shoulder at -x


def test_gait_alternates_legs_and_ends_together():
    cw = Coworker(D, [Walk([(1.5, 3.0)], speed=1.0, step_length=0.6)], seed=2, start=(1.5, 0.0, math.pi / 2), sway=0.0)
    ts = np.linspace(0.0, cw.duration, 301)
    sw = np.array([cw.leg_swing(t) for t in ts])
    np.testing.assert_allclose(sw[:, 0], -sw[:, 1], atol=1e-15)
    assert sw[:, 0].max() > 0.3 and sw[:, 0].min() < -0.3  # both legs lead in turn
    np.testing.assert_allclose(cw.leg_swing(cw.duration), 0.0, atol=1e-12)
    # five steps of 0.6 m: front-to-back ankle distance equals the step length at full split
    s, _, _ = cw.capsules(0.3)
    assert np.linalg.norm(s[5, :2] - s[6, :2]) == pytest.approx(math.hypot(0.6, D.leg_spacing), rel=1e-9)
    # legs move (a scanner sees two moving legs), the ankles stay near the floor
    ank = np.array([cw.capsules(t)[0][5:, 2] for t in ts])
    assert ank.min() >= D.lateral_malleolus_height - 1e-12 and ank.max() < 0.15


def test_reach_puts_wrist_on_target_within_ranges():
    cw = Coworker(D, SCRIPT, seed=0, sway=0.0)
    t_reach_end = 1.5 / 1.0 + 2.7 / 1.0 + 1.0 + 2.0
    _, e, _ = cw.capsules(t_reach_end - 1e-9)
    np.testing.assert_allclose(e[2], (-0.75, 0.9, 1.2), atol=1e-7)
    _, e, _ = cw.capsules(t_reach_end + 1.5)  # the reach is held while the right forearm goes out
    np.testing.assert_allclose(e[2], (-0.75, 0.9, 1.2), atol=1e-9)
    s, e, _ = cw.capsules(t_reach_end + 2.0)  # right forearm horizontal along the heading (-y)
    d = (e[4] - s[4]) / D.d4
    np.testing.assert_allclose(d, (0, -1, 0), atol=1e-12)
    for target in [(0.3, 0.4, 1.1), (0.4, 0.0, 1.5), (0.35, 0.2, 1.0), (0.0, 0.7, 1.3)]:
        a = reach_arm_angles(D, (0.0, 0.0), 0.0, "left", target)
        c = sc.perception.human_capsules_from_angles(D, (0.0, 0.0), 0.0, np.vstack([a, np.zeros(4)]))
        np.testing.assert_allclose(c.end[2], target, atol=1e-9)


def test_unreachable_target_raises():
    with pytest.raises(UnreachablePoseError, match="reachable distances"):
        reach_arm_angles(D, (0.0, 0.0), 0.0, "right", (1.5, 0.0, 1.4))
    with pytest.raises(UnreachablePoseError):
        Coworker(D, [Reach("left", (0.0, 0.2075, 1.439), 1.0)], start=(0.0, 0.0, 0.0))


def test_same_seed_same_motion_other_seed_other_sway():
    a, b, c = Coworker(D, SCRIPT, seed=7), Coworker(D, SCRIPT, seed=7), Coworker(D, SCRIPT, seed=8)
    ts = np.linspace(0.0, 12.0, 97)
    A = np.array([a.capsules(t)[0] for t in ts])
    np.testing.assert_array_equal(A, np.array([b.capsules(t)[0] for t in ts]))
    C = np.array([c.capsules(t)[0] for t in ts])
    assert np.abs(A - C).max() > 1e-3
    # the sway stays within its bound; without sway the torso is exactly on the path
    nominal = Coworker(D, SCRIPT, seed=7, sway=0.0)
    N = np.array([nominal.capsules(t)[0] for t in ts])
    assert np.abs(A[:, 0, :2] - N[:, 0, :2]).max() <= 0.01 + 1e-12
    np.testing.assert_array_equal(A[:, 5:], N[:, 5:])  # feet do not sway
    # pure in t: evaluating out of order changes nothing
    np.testing.assert_array_equal(a.capsules(3.3)[0], b.capsules(3.3)[0])


def test_mujoco_geoms_equal_capsules_and_imu_sites():
    cw = Coworker(D, SCRIPT, seed=5)
    mj, d = load_cell(sc.robots.iiwa14(), parts=(cw.mjcf_part(),), explicit_pairs=False)  # keep the geom classes
    assert cw.body_names == BODY_NAMES
    for t in [0.0, 0.77, 2.3, 4.9, 7.1, 9.4, 30.0]:
        cw.apply(d, t)
        mujoco.mj_forward(mj, d)
        s, e, r = cw.capsules(t)
        F = cw.frames(t)
        np.testing.assert_array_equal(cw.capsule_table(t), np.column_stack([s, e, r]))
        for c, name in enumerate(BODY_NAMES):
            g = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, name)
            R = d.geom_xmat[g].reshape(3, 3)
            hl = mj.geom_size[g, 1]
            assert mj.geom_size[g, 0] == pytest.approx(r[c])
            assert mj.geom_contype[g] == 2 and mj.geom_conaffinity[g] == 1  # class static: collides with robot
            np.testing.assert_allclose(d.geom_xpos[g] - hl * R[:, 2], s[c], atol=1e-12)
            np.testing.assert_allclose(d.geom_xpos[g] + hl * R[:, 2], e[c], atol=1e-12)
            np.testing.assert_allclose(R, F[c], atol=1e-12)
        for site, c in IMU_SITES:
            k = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, site)
            assert mj.site_bodyid[k] == mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, BODY_NAMES[c])
            Rs = d.site_xmat[k].reshape(3, 3)
            np.testing.assert_allclose(Rs, F[c], atol=1e-12)  # sites carry the segment frame
            if c == 0:  # chest IMU on the chest surface at chest height, in front (sec. 3.2.2)
                assert d.site_xpos[k][2] == pytest.approx(D.chest_height)
                front = (d.site_xpos[k] - 0.5 * (s[0] + e[0])) @ F[0][:, 0]
                assert front == pytest.approx(D.torso_radius)
            else:  # arm IMUs at mid-segment on the surface
                mid = 0.5 * (s[c] + e[c])
                assert np.linalg.norm(d.site_xpos[k] - mid) == pytest.approx(r[c])


def test_bad_scripts_raise_typed_errors():
    with pytest.raises(ConfigurationError, match="at least one"):
        Coworker(D, [])
    with pytest.raises(ConfigurationError, match=r"script\[0\] \(Walk\).speed must be > 0"):
        Coworker(D, [Walk([(0.0, 1.0)], speed=0.0)])
    with pytest.raises(ConfigurationError, match="zero length"):
        Coworker(D, [Walk([(1.5, 0.0)])], start=(1.5, 0.0, 0.0))
    with pytest.raises(ConfigurationError, match="duration"):
        Coworker(D, [Stand(-1.0)])
    with pytest.raises(ConfigurationError, match="side"):
        Coworker(D, [HoldForearmOut("middle", 1.0)])
    with pytest.raises(ConfigurationError, match="azimuth must lie within"):
        Coworker(D, [HoldForearmOut("left", 1.0, azimuth=2.0)])
    with pytest.raises(ConfigurationError, match="waypoints holds NaN"):
        Coworker(D, [Walk([(np.nan, 1.0)])])
    with pytest.raises(ConfigurationError, match="waypoints must have shape"):
        Coworker(D, [Walk([(1.0, 1.0, 1.0)])])
    with pytest.raises(ConfigurationError, match="target must have shape"):
        Coworker(D, [Reach("left", (1.0, 0.0), 1.0)])
    with pytest.raises(ConfigurationError, match="unknown segment type str"):
        Coworker(D, ["walk"])
    with pytest.raises(ConfigurationError, match="start"):
        Coworker(D, [Stand(1.0)], start=(0.0, 0.0))
    with pytest.raises(ConfigurationError, match="sway must be >= 0"):
        Coworker(D, [Stand(1.0)], sway=-0.01)
    cw = Coworker(D, [Stand(1.0)])
    with pytest.raises(InputValueError, match="t must be >= 0 s"):
        cw.capsules(-0.1)
    with pytest.raises(NonFiniteError):
        cw.capsules(np.nan)
    _mj, d = load_cell(sc.robots.iiwa14())
    with pytest.raises(InputValueError, match="mocap body"):
        cw.apply(d, 0.0)
