"""QR method kernels (geometry._qr_kernels) against Alg. 3.1 with numpy's QR and the exact minimum."""

from __future__ import annotations

import numpy as np
from capsule_cases import GEOMETRY_SETTINGS, degenerate_pair, random_segments, with_scale
from capsule_oracles import alg31_d2, ericson_d2, exact_d2
from hypothesis import given

from safecobot.geometry import _qr_kernels as Q
from safecobot.geometry import _segment_kernels as S


def _qr_pair_args(p1, u1, p2, u2):
    s1, s2 = u1 - p1, u2 - p2
    rho = float(np.linalg.norm(s1))
    e = float(s2 @ s2)
    return (*(p1 - p2), *(s1 / rho), rho, *s2, e, 1.0 / e if e > S.LEN2_TINY else 0.0)


def _qr_all(P, U):
    out = np.full((len(P), len(P)), np.nan)
    assert Q.all_pairs_qr_kernel(P, U, out) == S.OK
    return out


def test_qr_pair_matches_algorithm_3_1_with_numpy_qr():
    rng = np.random.default_rng(11)
    for _ in range(300):
        p1, u1, p2, u2 = rng.uniform(-100, 100, (4, 3))
        d2 = Q.qr_d2(*_qr_pair_args(p1, u1, p2, u2))
        exact = exact_d2(p1, u1, p2, u2)
        if d2 == -1.0:  # handed over: only for nearly touching pairs
            assert exact < 2 * Q.CANCELLATION * 4 * 200.0**2
            continue
        assert abs(d2 - alg31_d2(p1, u1, p2, u2)) <= 1e-11 * 100.0**2
        assert abs(d2 - exact) <= 1e-11 * 100.0**2


def test_qr_params_give_the_qr_distance():
    rng = np.random.default_rng(12)
    for _ in range(300):
        p1, u1, p2, u2 = rng.uniform(-100, 100, (4, 3))
        args = _qr_pair_args(p1, u1, p2, u2)
        s, t, where = Q.qr_params(*args)
        assert where != Q.WHERE_PARALLEL and 0 <= s <= 1 and 0 <= t <= 1
        assert abs(S.gap2(*(p1 - p2), *(u1 - p1), *(u2 - p2), s, t) - Q.qr_d2(*args)) <= 1e-11 * 100.0**2


def test_nearly_touching_pairs_are_handed_over_and_stay_accurate():
    rng = np.random.default_rng(17)
    for _ in range(200):
        p1, u1, d = rng.uniform(-100, 100, (3, 3))
        c = p1 + rng.uniform(0, 1) * (u1 - p1)  # a point of segment 1
        n = np.cross(u1 - p1, d)
        n *= 10.0 ** rng.uniform(-9, -2) / np.linalg.norm(n)  # lift segment 2 off it by 1e-9 .. 1e-2 m
        p2, u2 = c + n - rng.uniform(0, 1) * d, c + n + rng.uniform(0, 1) * d
        D = _qr_all(np.array([p1, p2]), np.array([u1, u2]))
        exact = exact_d2(p1, u1, p2, u2)
        assert abs(np.sqrt(D[0, 1]) - np.sqrt(exact)) <= 1e-7 * np.sqrt(exact) + 1e-13
        if exact < 1e-7:
            assert Q.qr_d2(*_qr_pair_args(p1, u1, p2, u2)) == -1.0


def test_near_parallel_pairs_are_handed_over():
    p1, u1 = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    for angle in (1e-4, 1e-6, 1e-9, 1e-12, 0.0):
        p2, u2 = np.array([0.3, 1.0, 0]), np.array([1.3, 1.0 + angle, 0])
        assert Q.qr_d2(*_qr_pair_args(p1, u1, p2, u2)) == -1.0
        assert Q.qr_params(*_qr_pair_args(p1, u1, p2, u2))[2] == Q.WHERE_PARALLEL
    assert Q.qr_d2(*_qr_pair_args(p1, u1, np.array([0.3, 1, 0]), np.array([0.3, 1, 0]))) == -1.0  # zero-length j


def test_all_pairs_kernel_random_set_against_exact():
    P, U = random_segments(np.random.default_rng(13), 60)
    D = _qr_all(P, U)
    iu = np.triu_indices(60, 1)
    ref = np.array([exact_d2(P[i], U[i], P[j], U[j]) for i, j in zip(*iu)])
    assert np.abs(D[iu] - ref).max() <= 1e-12 * 200.0**2
    assert np.all(D[np.tril_indices(60)] == 0.0)


@GEOMETRY_SETTINGS
@given(degenerate_pair())
def test_all_pairs_kernel_degenerate_pairs(case):
    kind, p1, u1, p2, u2, L = with_scale(case)
    ref = exact_d2(p1, u1, p2, u2)
    for P, U in ((np.array([p1, p2]), np.array([u1, u2])), (np.array([p2, p1]), np.array([u2, u1]))):
        D = _qr_all(P, U)
        assert np.isfinite(D).all() and D[0, 1] >= 0.0, kind
        # squared distances are differences of squares (eq. 3.9): absolute error ~ eps * L^2 / sin(angle)
        assert abs(D[0, 1] - ref) <= 4e-12 * L * L, (kind, D[0, 1], ref)


def test_zero_length_rows_and_points():
    P = np.array([[0.0, 0, 0], [5, 0, 0], [0, 3, 0], [0, 3, 0]])
    U = np.array([[0.0, 0, 0], [5, 0, 0], [0, 3, 4], [0, 3, 0]])
    D = _qr_all(P, U)
    np.testing.assert_allclose(D[0, 1:], [25, 9, 9])
    np.testing.assert_allclose(D[1, 2:], [34, 34])
    assert D[2, 3] == 0.0


def test_where_frequencies_match_the_reference_study():
    """Where the closest point lies for random pairs (200k pairs, classified as the thesis author's QR code does):
    inside 41.9 %, edges A/B/D3/E3 about 12 % each, the four vertex cases about 2.5 % each."""
    P, U = random_segments(np.random.default_rng(14), 400)
    counts = np.zeros(len(Q.WHERE_NAMES), np.int64)
    assert Q.qr_where_histogram(P, U, counts) == S.OK
    f = dict(zip(Q.WHERE_NAMES, counts / counts.sum()))
    assert abs(f["C"] - 0.419) < 0.02
    for edge in ("A", "B", "D3", "E3"):
        assert abs(f[edge] - 0.12) < 0.01, edge
    assert abs(f["vertex"] - 0.10) < 0.01
    assert f["parallel"] + f["point"] == 0.0


def test_precision_against_ericson_eq_3_10():
    """The thesis' precision test (eq. 3.10) on 400 segments in [-100, 100]^3 (5000 in the benchmark)."""
    P, U = random_segments(np.random.default_rng(15), 400)
    D = np.sqrt(_qr_all(P, U))
    iu = np.triu_indices(400, 1)
    sample = np.random.default_rng(16).choice(len(iu[0]), 3000, replace=False)
    qr = D[iu][sample]
    er = np.sqrt([ericson_d2(P[i], U[i], P[j], U[j]) for i, j in zip(iu[0][sample], iu[1][sample])])
    e = 2 * np.abs(qr - er) / (qr + er)
    assert e.max() < 1e-8 and e.mean() < 1e-10  # thesis, 5000 segments: max 1.06e-8, mean 4.87e-10
