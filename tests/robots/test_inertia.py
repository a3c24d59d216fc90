"""Inertia validation, repair and random generation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safecobot.errors import InertiaError
from safecobot.robots.inertia import check_inertia, principal_moments, random_inertia, repair_triangle


@given(st.integers(0, 2**32 - 1), st.floats(1e-4, 10.0))
@settings(max_examples=50, deadline=None)
def test_random_inertia_is_valid(seed, scale):
    I = random_inertia(np.random.default_rng(seed), scale)
    check_inertia(I, 1)
    np.testing.assert_allclose(I, I.T)


@given(st.lists(st.floats(1e-3, 1.0), min_size=3, max_size=3), st.integers(0, 1000))
@settings(max_examples=50, deadline=None)
def test_repair_lands_on_the_boundary_and_keeps_trace_and_axes(moments, seed):
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    I = (Q * np.array(moments)) @ Q.T
    fixed = repair_triangle(I)
    lam = principal_moments(fixed)
    assert lam[0] + lam[1] >= lam[2] * (1 - 1e-12)
    assert np.trace(fixed) == pytest.approx(np.trace(I))
    if sorted(moments)[0] + sorted(moments)[1] >= sorted(moments)[2]:
        np.testing.assert_allclose(fixed, I, atol=1e-15)
    else:
        assert 0.0 < (lam[0] + lam[1] - lam[2]) / lam[2] < 2e-6  # just inside the boundary
        # principal axes unchanged: the repaired tensor commutes with the original
        np.testing.assert_allclose(fixed @ I, I @ fixed, atol=1e-12)


def test_messages_name_the_link():
    with pytest.raises(InertiaError, match="link 3"):
        check_inertia(np.diag([1.0, 1.0, 3.0]), 3)
    with pytest.raises(InertiaError, match="positive definite"):
        check_inertia(np.diag([1.0, 1.0, 0.0]), 1)
    with pytest.raises(InertiaError, match="NaN"):
        check_inertia(np.full((3, 3), np.nan), 1)
