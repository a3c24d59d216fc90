"""all_pairs_squared / all_pairs (geometry.all_pairs): methods, layout, errors."""

from __future__ import annotations

import numpy as np
import pytest
from capsule_cases import random_segments
from capsule_oracles import coal_capsule_distance, exact_d2

import safecobot as sc
from safecobot.errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError

g = sc.geometry


def test_every_method_agrees_with_exact_on_random_sets():
    P, U = random_segments(np.random.default_rng(41), 40)
    iu = np.triu_indices(40, 1)
    ref = np.array([exact_d2(P[i], U[i], P[j], U[j]) for i, j in zip(*iu)])
    for method in g.METHODS:
        D = g.all_pairs_squared(P, U, method)
        assert D.shape == (40, 40) and np.all(D[np.tril_indices(40)] == 0.0)
        assert np.abs(D[iu] - ref).max() <= 1e-12 * 200.0**2, method


def test_degenerate_set_all_methods_finite_and_exact():
    # parallel, anti-parallel, collinear, zero-length, touching and crossing segments in one set
    P = np.array([[0, 0, 0], [0, 1, 0], [3, 1, 0], [2, 0, 0], [5, 0, 0], [1, 0, 0], [1, -1, 1], [7, 7, 7.0]])
    U = np.array([[2, 0, 0], [2, 1, 0], [1, 1, 0], [4, 0, 0], [5, 0, 0], [1, 2, 0], [1, 1, -1], [7, 7, 7.0]])
    iu = np.triu_indices(len(P), 1)
    ref = np.array([exact_d2(P[i], U[i], P[j], U[j]) for i, j in zip(*iu)])
    for method in g.METHODS:
        D = g.all_pairs_squared(P, U, method)
        np.testing.assert_allclose(D[iu], ref, rtol=1e-14, atol=1e-14, err_msg=method)


def test_out_buffer_is_fully_written():
    P, U = random_segments(np.random.default_rng(42), 12)
    out = np.full((12, 12), np.nan)
    assert g.all_pairs_squared(P, U, out=out) is out
    assert np.isfinite(out).all() and np.all(out[np.tril_indices(12)] == 0.0)
    with pytest.raises(InputShapeError):
        g.all_pairs_squared(P, U, out=np.empty((12, 11)))
    with pytest.raises(InputShapeError):
        g.all_pairs_squared(P, U, out=np.empty((12, 12), dtype=np.float32))


def test_signed_capsule_distances_against_coal():
    rng = np.random.default_rng(43)
    P, U = random_segments(rng, 15, -1.0, 1.0)
    R = rng.uniform(0.0, 0.3, 15)
    D = g.all_pairs(P, U, R)
    for i in range(15):
        for j in range(i + 1, 15):
            assert D[i, j] == pytest.approx(coal_capsule_distance(P[i], U[i], R[i], P[j], U[j], R[j]), abs=1e-7)
    assert np.all(D[np.tril_indices(15)] == 0.0)


def test_bad_inputs():
    P, U = random_segments(np.random.default_rng(44), 5)
    with pytest.raises(InputValueError, match=r"method must be one of \['ericson', .*got 'fastest'"):
        g.all_pairs_squared(P, U, method="fastest")
    with pytest.raises(InputShapeError):
        g.all_pairs_squared(P[:, :2], U[:, :2])
    with pytest.raises(InputShapeError):
        g.all_pairs_squared(P, U[:4])
    with pytest.raises(InputTypeError):
        g.all_pairs_squared([["a", "b", "c"]], U[:1])
    for bad in (np.nan, -np.inf, 1e51):
        Q = P.copy()
        Q[3, 2] = bad
        with pytest.raises(NonFiniteError, match=r"U|P"):
            g.all_pairs_squared(P, Q)
    with pytest.raises(InputValueError, match=r"R must be >= 0, got \[-1.0"):
        g.all_pairs(P, U, -np.ones(5))
    with pytest.raises(NonFiniteError, match="R holds NaN"):
        g.all_pairs(P, U, np.full(5, np.nan))
    with pytest.raises(NonFiniteError, match="R holds values beyond"):
        g.all_pairs(P, U, np.full(5, 1e60))
    with pytest.raises(InputShapeError, match=r"R must have shape \(5,\)"):
        g.all_pairs(P, U, np.ones(4))
    with pytest.raises(InputShapeError, match=r"U must have shape \(5, 3\)"):
        g.all_pairs_squared(P, U[:4])
    assert g.all_pairs_squared(np.empty((0, 3)), np.empty((0, 3))).shape == (0, 0)


def test_signed_distances_equal_the_squared_ones_minus_the_radii_bitwise():
    rng = np.random.default_rng(45)
    P, U = random_segments(rng, 12, -1.0, 1.0)
    R = rng.uniform(0.0, 0.2, 12)
    for method in g.METHODS:
        D2 = g.all_pairs_squared(P, U, method)
        ref = np.sqrt(D2) - R[:, None] - R[None, :]
        ref[np.tril_indices(12)] = 0.0
        out = np.full((12, 12), np.nan)
        assert g.all_pairs(P, U, R, method, out=out) is out
        np.testing.assert_array_equal(out, ref)
