"""Motion groups, dominant axis (Tables 4.1-4.2), moment split (eqs. 4.6-4.10), switching only at rest."""

import numpy as np

from safecobot.control.handguide import (
    LINEAR,
    REST,
    ROLL,
    TILT,
    MotionGroupSelector,
    dominant_axis,
    force_command,
    force_command_eef,
    moment_command,
    moment_commands,
)


def test_dominant_axis_follows_table_4_1():
    assert dominant_axis([3.0, -9.0, 2.0]) == 1
    assert dominant_axis([-10.0, 9.0, 2.0]) == 0
    assert dominant_axis([0.0, 0.0, -1.0]) == 2
    assert dominant_axis([5.0, -5.0, 1.0]) == -1  # no strict maximum: no axis
    np.testing.assert_array_equal(force_command([3.0, -9.0, 2.0], 1), [0.0, -9.0, 0.0])


def test_eef_referenced_command_is_along_an_eef_axis(rng):
    from scipy.spatial.transform import Rotation

    R = Rotation.random(random_state=3).as_matrix()
    f_e = np.array([1.0, -2.0, 7.0])
    cmd = force_command_eef(f_e, R, dominant_axis(f_e))
    np.testing.assert_allclose(cmd, 7.0 * R[:, 2])  # eq. 4.21


def test_moment_split_sums_to_the_moment(rng):
    from scipy.spatial.transform import Rotation

    R = Rotation.random(random_state=5).as_matrix()
    m_e = rng.normal(size=3)
    m_xy, m_z = moment_commands(m_e, R)
    np.testing.assert_allclose(m_xy + m_z, R @ m_e)
    np.testing.assert_allclose(m_z, m_e[2] * R[:, 2])
    assert abs(m_xy @ R[:, 2]) < 1e-12
    _cmd, g = moment_command(m_xy, m_z)
    assert g == (TILT if np.linalg.norm(m_xy) > np.linalg.norm(m_z) else ROLL)


def test_selector_switches_only_at_rest():
    s = MotionGroupSelector(8.0, 0.6, 0.45)
    assert s.select([1.0, 0.0, 0.0], np.zeros(3), np.zeros(3)) == (REST, -1)
    assert s.select([12.0, 3.0, 0.0], np.zeros(3), np.zeros(3)) == (LINEAR, 0)
    s.update(True)
    # while moving, a larger y force or a moment does not switch the group
    assert s.select([9.0, 30.0, 0.0], np.array([2.0, 0, 0]), np.zeros(3)) == (LINEAR, 0)
    s.update(False)  # at rest: free again
    assert s.select([9.0, 30.0, 0.0], np.zeros(3), np.zeros(3)) == (LINEAR, 1)
    s.update(False)
    assert s.select([1.0, 0.0, 0.0], np.zeros(3), np.array([0, 0, 1.0])) == (ROLL, -1)
    s.update(False)
    assert s.select([9.0, 0.0, 0.0], np.array([3.0, 0, 0]), np.zeros(3)) == (TILT, -1)  # 5x threshold beats 1.1x
