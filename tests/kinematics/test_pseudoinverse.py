"""pinv, dls, singular values (eqs. 2.7-2.8)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from safecobot.errors import InputShapeError, NonFiniteError
from safecobot.kinematics import dls, manipulability, pinv, singular_values

matrices = arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 9)),
                  elements=st.floats(-10, 10, allow_nan=False, allow_infinity=False))


@given(matrices)
@settings(max_examples=60, deadline=None)
def test_pinv_satisfies_the_penrose_conditions(J):
    X = pinv(J)
    tol = 1e-8 * max(1.0, np.abs(J).max()) ** 2
    np.testing.assert_allclose(J @ X @ J, J, atol=tol * max(1.0, np.abs(X).max()))
    np.testing.assert_allclose((J @ X).T, J @ X, atol=1e-8)
    np.testing.assert_allclose((X @ J).T, X @ J, atol=1e-8)


def test_pinv_equals_eq_2_7_for_full_row_rank():
    J = np.random.default_rng(0).normal(size=(6, 7))
    np.testing.assert_allclose(pinv(J), J.T @ np.linalg.inv(J @ J.T), atol=1e-12)


def test_pinv_stays_bounded_at_a_singularity():
    J = np.array([[1.0, 0.0], [1.0, 1e-14]])
    assert np.abs(pinv(J)).max() < 10.0


def test_dls_matches_eq_2_8_and_tends_to_pinv():
    J = np.random.default_rng(1).normal(size=(6, 7))
    lam = 0.1
    np.testing.assert_allclose(dls(J, lam), J.T @ np.linalg.inv(J @ J.T + lam**2 * np.eye(6)), atol=1e-12)
    np.testing.assert_allclose(dls(J, 1e-9), pinv(J), atol=1e-6)


def test_manipulability_and_singular_values():
    J = np.diag([3.0, 2.0])
    np.testing.assert_allclose(singular_values(J), [3.0, 2.0])
    assert manipulability(J) == pytest.approx(6.0)


def test_bad_input():
    with pytest.raises(InputShapeError):
        pinv(np.zeros(3))
    with pytest.raises(NonFiniteError):
        pinv(np.array([[np.nan, 1.0]]))
    with pytest.raises(InputShapeError):
        dls(np.eye(2), 0.0)
