"""Robust closest points, contact normal and input checks (geometry._segment_kernels)."""

from __future__ import annotations

import numpy as np
import pytest
from capsule_cases import GEOMETRY_SETTINGS, degenerate_pair, with_scale
from capsule_oracles import brute_d2, exact_candidates, exact_d2
from hypothesis import given

from safecobot._kernel_call import Status
from safecobot.geometry import _segment_kernels as S


def _robust_d2(p1, u1, p2, u2):
    y, s1, s2 = p1 - p2, u1 - p1, u2 - p2
    s, t = S.closest_params(*y, *s1, *s2)
    assert 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0
    return S.gap2(*y, *s1, *s2, s, t)


@GEOMETRY_SETTINGS
@given(degenerate_pair())
def test_closest_params_matches_exact_minimum(case):
    kind, p1, u1, p2, u2, L = with_scale(case)
    d = np.sqrt(_robust_d2(p1, u1, p2, u2))
    assert abs(d - np.sqrt(exact_d2(p1, u1, p2, u2))) <= 1e-13 * L, kind


def test_closest_params_random_against_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(200):
        p1, u1, p2, u2 = rng.uniform(-100, 100, (4, 3))
        d2 = _robust_d2(p1, u1, p2, u2)
        assert d2 <= brute_d2(p1, u1, p2, u2, n=41) * (1 + 1e-12) + 1e-12
        assert abs(d2 - exact_d2(p1, u1, p2, u2)) <= 1e-11 * 100.0**2


def test_parallel_overlap_tie_rule():
    # infinitely many closest pairs (distance 1 along the overlap): the first candidate attaining
    # the minimum in the order s = 0, s = 1, t = 0, t = 1 wins, here u1 and its foot on segment 2
    s, t = S.closest_params(-0.5, -1.0, 0.0, 2.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    assert (s, t) == (1.0, 0.75)


def test_exact_candidates_cover_the_interior_case():
    cands = exact_candidates([0, 0, 0], [2, 0, 0], [1, -1, 1], [1, 1, 1])
    assert min(c[0] for c in cands) == 1 and any(0 < c[1] < 1 and 0 < c[2] < 1 for c in cands)


@pytest.mark.parametrize(
    "v, s1, s2, m, expect",
    [
        ((0.0, 0.0, 0.0), (2, 0, 0), (0, 1, 0), (0, 0.5, 0), (0, 0, 1)),  # crossing: common perpendicular
        ((0.0, 0.0, 0.0), (2, 0, 0), (0, 1, 0), (0, 0, -1), (0, 0, -1)),  # ... turned towards m
        ((0.0, 0.0, 0.0), (1, 0, 0), (1, 0, 0), (1, 0, 0), (1, 0, 0)),  # collinear: midpoint direction
        ((0.0, 0.0, 0.0), (1, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 1)),  # S x e_y, the axis' perpendicular
        ((0.0, 0.0, 0.0), (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 1)),  # two coincident points: +z
        ((3e-300, 0.0, 4e-300), (1, 0, 0), (0, 1, 0), (0, 0, 0), (0, 0, 1)),  # below rounding level
        ((3.0, 0.0, 4.0), (1, 0, 0), (0, 1, 0), (0, 0, 0), (0.6, 0, 0.8)),  # the usual v / |v|
    ],
)
def test_contact_normal_rules(v, s1, s2, m, expect):
    n = np.array(S.contact_normal(*v, *np.asarray(s1, float), *np.asarray(s2, float), *np.asarray(m, float), 1.0))
    np.testing.assert_allclose(n, expect, atol=1e-15)
    assert abs(np.linalg.norm(n) - 1.0) < 1e-15


def test_scale_free_unit_survives_extremes():
    for v in ((1e-310, 0.0, 0.0), (1e300, 1e300, 1e300), (0.0, -5e-324, 0.0)):
        n = np.array(S.scale_free_unit(*v))
        assert np.isfinite(n).all() and abs(np.linalg.norm(n) - 1) < 1e-15


def test_input_checks():
    good = np.ones((4, 3))
    assert S.coords_ok(good) and S.vector_ok(good[0])
    for bad in (np.nan, np.inf, -np.inf, 2e50):
        x = good.copy()
        x[2, 1] = bad
        assert not S.coords_ok(x) and not S.vector_ok(x[2])
    assert S.radii_status(np.array([0.0, 1.0])) == Status.OK
    assert S.radii_status(np.array([0.1, -1e-9])) == Status.NEGATIVE
    assert S.radii_status(np.array([np.nan, -1.0])) == Status.NONFINITE


def test_pack_segments_table():
    P = np.array([[0.0, 0, 0], [1, 1, 1]])
    U = np.array([[3.0, 4, 0], [1, 1, 1]])
    T = np.empty((S.TABLE_ROWS, 2))
    assert S.pack_segments(P, U, T) == Status.OK
    np.testing.assert_array_equal(T[:, 0], [0, 0, 0, 3, 4, 0, 25, 1 / 25])
    np.testing.assert_array_equal(T[:, 1], [1, 1, 1, 0, 0, 0, 0, 0])  # zero length: 1/|S|^2 stored as 0
    assert S.pack_segments(P, U[:1], T) == Status.SHAPE
    assert S.pack_segments(P, np.full((2, 3), np.nan), T) == Status.NONFINITE
