"""Quaternion (w, x, y, z) and rotation-vector helpers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import InputShapeError, InputValueError, NonFiniteError
from safecobot.kinematics import matrix_from_quaternion_wxyz, pose_error, quaternion_wxyz_from_matrix, rotation_vector


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3), st.floats(0.0, np.pi)
)
@settings(max_examples=100, deadline=None)
def test_rotation_vector_inverts_rodrigues_up_to_pi(axis, angle):
    R = _rot(axis, angle)
    v = rotation_vector(R)
    np.testing.assert_allclose(_rot(v, np.linalg.norm(v)) if np.linalg.norm(v) > 0 else np.eye(3), R, atol=1e-9)
    assert np.linalg.norm(v) == pytest.approx(angle, abs=1e-9)


@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 1e-3))
@settings(max_examples=100, deadline=None)
def test_quaternion_round_trip_is_w_first(qv):
    qv = np.array(qv) / np.linalg.norm(qv)
    R = matrix_from_quaternion_wxyz(qv)
    q2 = quaternion_wxyz_from_matrix(R)
    assert q2[0] >= 0
    # q and -q are the same rotation; with w >= 0 the pick is unique unless w == 0
    assert np.allclose(q2, qv, atol=1e-9) or np.allclose(q2, -qv, atol=1e-9)


def test_w_first_convention():
    R = matrix_from_quaternion_wxyz([np.cos(0.25), 0, 0, np.sin(0.25)])  # 0.5 rad about z
    np.testing.assert_allclose(R, _rot([0, 0, 1], 0.5), atol=1e-15)


def test_pose_error():
    T = np.eye(4)
    Tt = np.eye(4)
    Tt[:3, :3] = _rot([1, 0, 0], 0.3)
    Tt[:3, 3] = [0.1, 0.2, 0.3]
    np.testing.assert_allclose(pose_error(Tt, T), [0.1, 0.2, 0.3, 0.3, 0, 0], atol=1e-12)


def test_quaternion_product_conjugate_and_rotation_match_matrices(rng):
    from safecobot.kinematics.rotations import (
        quaternion_wxyz_conjugate,
        quaternion_wxyz_multiply,
        rotate_by_quaternion_wxyz,
    )

    q = rng.normal(size=(6, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = rng.normal(size=(6, 4))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    v = rng.normal(size=(6, 3))
    pq = quaternion_wxyz_multiply(p, q)
    for k in range(6):
        Rp, Rq = matrix_from_quaternion_wxyz(p[k]), matrix_from_quaternion_wxyz(q[k])
        np.testing.assert_allclose(matrix_from_quaternion_wxyz(pq[k]), Rp @ Rq, atol=1e-12)
        np.testing.assert_allclose(rotate_by_quaternion_wxyz(q[k], v[k]), Rq @ v[k], atol=1e-12)
        np.testing.assert_allclose(matrix_from_quaternion_wxyz(quaternion_wxyz_conjugate(q[k])), Rq.T, atol=1e-12)
    np.testing.assert_allclose(
        rotate_by_quaternion_wxyz(q, v),
        np.einsum("kij,kj->ki", np.array([matrix_from_quaternion_wxyz(x) for x in q]), v),
        atol=1e-12,
    )  # broadcast over rows


def test_canonical_quaternion_normalises_and_puts_w_first_non_negative():
    from safecobot.kinematics.rotations import canonical_quaternion_wxyz

    q = canonical_quaternion_wxyz([-2.0, 0.0, 0.0, 2.0])
    np.testing.assert_allclose(q, [np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5)], atol=1e-15)
    many = canonical_quaternion_wxyz(np.array([[0.0, 0.0, 0.0, -3.0], [-1.0, 0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(np.linalg.norm(many, axis=1), 1.0, atol=1e-15)
    assert (many[:, 0] >= 0.0).all()


def test_unit_quaternion_checks_shape_finiteness_and_norm():
    from safecobot.kinematics.rotations import unit_quaternion_wxyz

    np.testing.assert_allclose(
        unit_quaternion_wxyz([-0.1, 0.0, -1.1, 0.0]), np.array([0.1, 0.0, 1.1, 0.0]) / np.hypot(0.1, 1.1)
    )
    with pytest.raises(InputShapeError, match=r"quaternion must have shape \(4,\)"):
        unit_quaternion_wxyz([1.0, 0.0, 0.0])
    with pytest.raises(NonFiniteError):
        unit_quaternion_wxyz([np.nan, 0.0, 0.0, 1.0])
    with pytest.raises(InputValueError, match="norm above"):
        unit_quaternion_wxyz(np.zeros((2, 4)), "q", (2, 4))
    with pytest.raises(InputValueError, match=r"norm in \(0.5, 2\), got norm 3"):
        unit_quaternion_wxyz([3.0, 0.0, 0.0, 0.0], norm_range=(0.5, 2.0))


def test_single_quaternion_path_equals_the_broadcast_path_bitwise(rng):
    from safecobot.kinematics.rotations import (
        canonical_quaternion_wxyz,
        quaternion_wxyz_multiply,
        rotate_by_quaternion_wxyz,
    )

    q = rng.normal(size=(50, 4)) * rng.choice([1e-3, 1.0, 1e3], size=(50, 1))
    q[::7, 0] = -np.abs(q[::7, 0])  # negative w: flipped to the w >= 0 hemisphere
    v = rng.normal(size=(50, 3))
    unit = canonical_quaternion_wxyz(q)
    many = (canonical_quaternion_wxyz(q), quaternion_wxyz_multiply(q, q[::-1]), rotate_by_quaternion_wxyz(unit, v))
    for k in range(50):
        np.testing.assert_array_equal(canonical_quaternion_wxyz(q[k]), many[0][k])
        np.testing.assert_array_equal(quaternion_wxyz_multiply(q[k], q[::-1][k]), many[1][k])
        np.testing.assert_array_equal(rotate_by_quaternion_wxyz(unit[k], v[k]), many[2][k])
    assert np.isnan(canonical_quaternion_wxyz(np.zeros(4))).all()


@pytest.mark.parametrize("perm", [(0, 1, 2), (1, 2, 0), (2, 0, 1)])
def test_shepperd_branches_near_pi(perm):
    # rotations by pi about each axis make every branch of Shepperd's method the largest once
    for axis in np.eye(3)[list(perm)]:
        for angle in (np.pi, np.pi - 1e-9, 2.0):
            R = _rot(axis, angle)
            q = quaternion_wxyz_from_matrix(R)
            assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-15
            np.testing.assert_allclose(matrix_from_quaternion_wxyz(q), R, atol=1e-12)
            np.testing.assert_allclose(np.linalg.norm(rotation_vector(R)), angle, atol=1e-8)
    with pytest.raises(InputShapeError, match=r"\(3, 3\)"):
        quaternion_wxyz_from_matrix(np.eye(4))
