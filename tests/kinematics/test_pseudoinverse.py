"""pinv, dls, singular values (eqs. 2.7-2.8)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from safecobot.errors import InputShapeError, InputValueError, NonFiniteError
from safecobot.kinematics import dls, manipulability, pinv, singular_values

# Entries below 1e-100 are flushed to 0: pinv deliberately treats singular values under 1e-150 as
# zero (numpy would return ~1e+234 for J = [[1e-234]]); test_pinv_stays_finite covers that range.
matrices = arrays(
    np.float64,
    st.tuples(st.integers(1, 6), st.integers(1, 9)),
    elements=st.floats(-10, 10, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-100 else x),
)


@given(matrices)
@settings(max_examples=60, deadline=None)
def test_pinv_matches_numpy_and_the_first_penrose_condition(J):
    X = pinv(J)
    assert np.isfinite(X).all()
    smax = np.linalg.svd(J, compute_uv=False).max(initial=0.0)
    np.testing.assert_allclose(X, np.linalg.pinv(J, rcond=1e-10), atol=1e-8 * max(1.0, np.abs(X).max()))
    # J X J = J up to the singular values cut off (below 1e-10 s_max)
    np.testing.assert_allclose(J @ X @ J, J, atol=1e-8 * max(1.0, smax))


@given(st.floats(0.0, 1e-100))
@settings(max_examples=30, deadline=None)
def test_pinv_stays_finite(tiny):
    X = pinv(np.array([[tiny, 0.0], [0.0, 1.0]]))
    assert np.isfinite(X).all() and abs(X[1, 1] - 1.0) < 1e-15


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
    with pytest.raises(InputValueError, match=r"damping must be finite and > 0, got 0\.0"):
        dls(np.eye(2), 0.0)
    with pytest.raises(InputValueError, match="rcond must be >= 0"):
        pinv(np.eye(2), -1.0)
