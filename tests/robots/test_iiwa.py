"""iiwa7/iiwa14 data: DH table, flange options, published inertias and their repair, limits, capsules."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import InputValueError
from safecobot.robots import iiwa as iiwa_data
from safecobot.robots.inertia import principal_moments


@pytest.mark.parametrize(
    "make, d, total_mass",
    [
        (sc.robots.iiwa14, [0.36, 0, 0.42, 0, 0.40, 0, 0.126], 20.69987),
        (sc.robots.iiwa7, [0.34, 0, 0.40, 0, 0.40, 0, 0.126], 22.11193),
    ],
)
def test_dh_table_and_mass(make, d, total_mass):
    m = make()
    np.testing.assert_allclose(m.d, d)
    np.testing.assert_allclose(m.alpha, np.array([0, -1, 1, 1, -1, -1, 1]) * np.pi / 2)
    np.testing.assert_array_equal(m.a, np.zeros(7))
    assert m.mass.sum() == pytest.approx(total_mass)


def test_zero_pose_is_straight_up():
    for make, height in ((sc.robots.iiwa14, 1.306), (sc.robots.iiwa7, 1.266)):
        T = sc.kinematics.tcp_pose(make(), np.zeros(7))
        np.testing.assert_allclose(T[:3, 3], [0, 0, height], atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize(
    "flange, h",
    [
        ("none", 0.0),
        ("media_flange_electric", 0.035),
        ("Medien_Flansch_elektrisch", 0.035),
        ("media_flange_touch_pneumatic", 0.061),
    ],
)
def test_flange_options_move_the_tcp(flange, h):
    T = sc.kinematics.tcp_pose(sc.robots.iiwa14(flange), np.zeros(7))
    assert T[2, 3] == pytest.approx(1.306 + h)


def test_unknown_flange_is_refused():
    with pytest.raises(InputValueError, match="unknown flange"):
        sc.robots.iiwa14("suction_cup")


def test_link7_com_shifted_to_frame7():
    assert sc.robots.iiwa14().com[6, 2] == pytest.approx(0.07138 - 0.126)
    assert sc.robots.iiwa7().com[6, 2] == pytest.approx(0.01464 - 0.126)


@pytest.mark.parametrize(
    "published, model, repaired_links",
    [
        (iiwa_data.IIWA14_PUBLISHED_INERTIA, sc.robots.iiwa14, {4, 7}),
        (iiwa_data.IIWA7_PUBLISHED_INERTIA, sc.robots.iiwa7, {2}),
    ],
)
def test_only_triangle_violators_are_repaired_and_trace_is_kept(published, model, repaired_links):
    m = model()
    for i in range(7):
        lam = principal_moments(published[i])
        violates = lam[0] + lam[1] < lam[2] * (1 - 1e-9)
        assert violates == ((i + 1) in repaired_links)
        if violates:
            assert np.trace(m.inertia[i]) == pytest.approx(np.trace(published[i]))
            lam2 = principal_moments(m.inertia[i])
            assert 0.0 < (lam2[0] + lam2[1] - lam2[2]) / lam2[2] < 2e-6  # just inside the boundary
        else:
            np.testing.assert_allclose(m.inertia[i], published[i], atol=1e-18)


def test_limits_from_the_data_sheet():
    m = sc.robots.iiwa14()
    np.testing.assert_allclose(np.rad2deg(m.q_max), [170, 120, 170, 120, 170, 120, 175])
    np.testing.assert_allclose(m.tau_max, [320, 320, 176, 176, 110, 40, 40])
    np.testing.assert_allclose(np.rad2deg(sc.robots.iiwa7().qd_max), [98, 98, 100, 130, 140, 180, 180])


def test_capsules_join_shoulder_elbow_wrist_and_tcp():
    tool = np.eye(4)
    tool[2, 3] = 0.2
    m = sc.robots.iiwa14("media_flange_electric", tool=tool)
    q = np.array([0.3, -0.5, 0.2, 1.1, -0.4, 0.6, 0.1])
    T = sc.kinematics.link_frames(m, q)
    start, end, radius = sc.kinematics.capsule_endpoints(m, q)
    names = [c.name for c in m.capsules]
    assert names == ["base", "upper_arm", "forearm", "wrist_tool"]
    np.testing.assert_allclose(start[0], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(end[0], T[1, :3, 3], atol=1e-12)  # shoulder
    np.testing.assert_allclose(end[1], T[3, :3, 3], atol=1e-12)  # elbow
    np.testing.assert_allclose(end[2], T[5, :3, 3], atol=1e-12)  # wrist
    np.testing.assert_allclose(end[3], sc.kinematics.tcp_pose(m, q)[:3, 3], atol=1e-12)
    assert (radius > 0).all()
