"""Ericson baselines (geometry._ericson_kernels) against a line-by-line Python transcription."""

from __future__ import annotations

import numpy as np
from capsule_cases import GEOMETRY_SETTINGS, degenerate_pair, random_segments, with_scale
from capsule_oracles import ericson_d2, exact_d2
from hypothesis import given

from safecobot.geometry import _ericson_kernels as E
from safecobot.geometry import _segment_kernels as S

KERNELS = (E.all_pairs_ericson_kernel, E.all_pairs_ericson_modified_kernel, E.all_pairs_ericson_branchless_kernel)


def _run(kernel, P, U):
    out = np.full((len(P), len(P)), np.nan)
    assert kernel(P, U, out) == S.OK
    return out


def test_book_and_modified_reproduce_the_transcription_exactly():
    P, U = random_segments(np.random.default_rng(21), 50)
    iu = np.triu_indices(50, 1)
    ref = np.array([ericson_d2(P[i], U[i], P[j], U[j]) for i, j in zip(*iu)])
    book, modified = _run(E.all_pairs_ericson_kernel, P, U), _run(E.all_pairs_ericson_modified_kernel, P, U)
    np.testing.assert_allclose(book[iu], ref, rtol=1e-13, atol=1e-10)
    np.testing.assert_array_equal(book, modified)  # hoisting changes no arithmetic
    branchless = _run(E.all_pairs_ericson_branchless_kernel, P, U)
    np.testing.assert_allclose(branchless[iu], ref, rtol=1e-12, atol=1e-9)
    assert np.all(branchless[np.tril_indices(50)] == 0.0)


@GEOMETRY_SETTINGS
@given(degenerate_pair())
def test_degenerate_pairs_stay_close_to_exact(case):
    kind, p1, u1, p2, u2, L = with_scale(case)
    d = np.sqrt(exact_d2(p1, u1, p2, u2))
    assert abs(np.sqrt(ericson_d2(p1, u1, p2, u2)) - d) <= 5e-8 * L
    for kernel in KERNELS:
        D = _run(kernel, np.array([p1, p2]), np.array([u1, u2]))
        assert np.isfinite(D).all()
        # Ericson's normal equations lose ~eps / angle for near-parallel pairs (up to ~1e-8 L)
        assert abs(np.sqrt(D[0, 1]) - d) <= 5e-8 * L, (kind, kernel.__name__)


def test_ericson_params_point_cases():
    assert E.ericson_params(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)
    s, t = E.ericson_params(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 16.0)
    assert (s, t) == (0.0, 0.25)
    s, t = E.ericson_params(1.0, 0.0, 0.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 16.0, 0.0)
    assert (s, t) == (0.25, 0.0)
