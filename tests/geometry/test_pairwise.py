"""pairwise (geometry.pairwise): robot-vs-human capsule sets, closest pair, fast and checked paths."""

from __future__ import annotations

import numpy as np
import pytest
from capsule_oracles import coal_capsule_distance

import safecobot as sc
from safecobot.errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError
from safecobot.geometry._capsule_kernels import buffer_length

g = sc.geometry


def _sets(rng, ka=7, kb=10):
    PA, UA = rng.uniform(-1, 1, (ka, 3)), rng.uniform(-1, 1, (ka, 3))
    PB, UB = rng.uniform(-1, 1, (kb, 3)) + [0.8, 0, 0], rng.uniform(-1, 1, (kb, 3)) + [0.8, 0, 0]
    return PA, UA, rng.uniform(0.02, 0.15, ka), PB, UB, rng.uniform(0.02, 0.15, kb)


def _loop(PA, UA, RA, PB, UB, RB):
    return np.array(
        [
            [g.capsule_distance(PA[i], UA[i], RA[i], PB[j], UB[j], RB[j]).distance for j in range(len(PB))]
            for i in range(len(PA))
        ]
    )


def test_matrix_and_closest_pair_against_single_pairs_and_coal():
    rng = np.random.default_rng(51)
    for _ in range(20):
        args = _sets(rng)
        res = g.pairwise(*args)
        ref = _loop(*args)
        np.testing.assert_allclose(res.distances, ref, atol=1e-12)
        i, j = res.index
        assert (i, j) == np.unravel_index(np.argmin(ref), ref.shape)
        assert res.distance == res.distances[i, j] == pytest.approx(ref.min(), abs=1e-15)
        PA, UA, RA, PB, UB, RB = args
        assert res.distance == pytest.approx(coal_capsule_distance(PA[i], UA[i], RA[i], PB[j], UB[j], RB[j]), abs=1e-7)
        one = g.capsule_distance(PA[i], UA[i], RA[i], PB[j], UB[j], RB[j])
        np.testing.assert_allclose(res.point_a, one.point_1, atol=1e-14)
        np.testing.assert_allclose(res.point_b, one.point_2, atol=1e-14)
        np.testing.assert_allclose(res.normal, one.normal, atol=1e-12)


def test_robot_capsules_from_kinematics_against_a_human():
    model = sc.robots.iiwa14()
    start, end, radius = sc.kinematics.capsule_endpoints(model, np.zeros(model.n))  # links collinear at q = 0
    human_p = np.array([[0.6, 0.0, 0.2], [0.6, 0.0, 1.2], [0.6, 0.2, 1.1], [0.6, -0.2, 1.1]])
    human_u = np.array([[0.6, 0.0, 1.2], [0.6, 0.0, 1.5], [0.35, 0.2, 1.0], [0.6, -0.2, 0.7]])
    human_r = np.array([0.18, 0.1, 0.05, 0.05])
    res = g.pairwise(start, end, radius, human_p, human_u, human_r)
    ref = _loop(start, end, radius, human_p, human_u, human_r)
    np.testing.assert_allclose(res.distances, ref, atol=1e-12)
    assert np.isfinite(res.distances).all() and abs(np.linalg.norm(res.normal) - 1) < 1e-12


def test_out_is_reused_in_place_and_degenerate_capsules():
    rng = np.random.default_rng(52)
    PA, UA, RA, PB, UB, RB = _sets(rng, 3, 4)
    UA[1] = PA[1]  # a sphere in A
    UB[2] = PB[2] + 1e-9 * (UA[0] - PA[0])  # a near-point in B
    n = np.cross(UA[0] - PA[0], [0.3, -0.5, 0.8])
    n *= 0.3 / np.linalg.norm(n)
    PB[3], UB[3] = PA[0] + n, UA[0] + n  # parallel to A[0], 0.3 m away
    out = g.PairwiseResult(3, 4)
    assert g.pairwise(PA, UA, RA, PB, UB, RB, out=out) is out
    np.testing.assert_allclose(out.distances, _loop(PA, UA, RA, PB, UB, RB), atol=1e-12)
    assert out.distances[0, 3] == pytest.approx(0.3 - RA[0] - RB[3], abs=1e-12)
    view = out.distances
    PB += 5.0
    g.pairwise(PA, UA, RA, PB, UB, RB, out=out)
    assert out.distances is view and np.allclose(view, _loop(PA, UA, RA, PB, UB, RB), atol=1e-12)
    assert "PairwiseResult(shape=(3, 4)" in repr(out)


def test_inputs_needing_conversion_take_the_checked_path():
    rng = np.random.default_rng(53)
    args = _sets(rng, 4, 6)
    ref = g.pairwise(*args).distances.copy()
    PA, UA, RA, PB, UB, RB = args
    readonly = PA.copy()
    readonly.flags.writeable = False
    wide = np.zeros((4, 6))
    wide[:, ::2] = PA
    variants = [
        (PA.tolist(), UA, RA, PB, UB, RB.tolist()),
        (readonly, UA, RA, PB, UB, RB),
        (np.asfortranarray(PA), UA, RA, PB, UB, RB),
        (wide[:, ::2], UA, RA, PB, UB, RB),
        (PA, UA, RA.astype(np.float32), PB, UB, RB),
    ]
    out = g.PairwiseResult(4, 6)
    for v in variants:
        np.testing.assert_allclose(g.pairwise(*v, out=out).distances, ref, atol=1e-6)
        np.testing.assert_allclose(g.pairwise(*v).distances, ref, atol=1e-6)
    iA = (rng.integers(-2, 3, (4, 3)), rng.integers(-2, 3, (4, 3)) + 1)
    res = g.pairwise(*iA, [1, 1, 1, 1], PB, UB, RB)
    np.testing.assert_allclose(res.distances, _loop(*(a.astype(float) for a in iA), np.ones(4), PB, UB, RB), atol=1e-12)


def test_bad_inputs_raise_typed_errors():
    rng = np.random.default_rng(54)
    PA, UA, RA, PB, UB, RB = _sets(rng, 2, 3)
    out = g.PairwiseResult(2, 3)
    with pytest.raises(InputShapeError):
        g.pairwise(PA, UA[:1], RA, PB, UB, RB, out=out)
    with pytest.raises(InputShapeError):
        g.pairwise(PA, UA, RA, PB, UB, RB[:2])
    with pytest.raises(InputShapeError):
        g.pairwise(PA[:, :2], UA[:, :2], RA, PB, UB, RB)
    with pytest.raises(InputShapeError):
        g.pairwise(PA, UA, RA, PB, UB, RB, out=g.PairwiseResult(3, 3))
    with pytest.raises(InputTypeError):
        g.pairwise(PA, UA, RA, PB, UB, RB, out=np.empty(30))
    with pytest.raises(InputValueError, match="RA must be >= 0"):
        g.pairwise(PA, UA, -RA, PB, UB, RB, out=out)
    with pytest.raises(InputValueError, match="RB must be >= 0"):
        g.pairwise(PA, UA, RA, PB, UB, -RB)
    with pytest.raises(InputShapeError):
        g.PairwiseResult(0, 3)
    with pytest.raises(InputShapeError):
        g.pairwise(np.empty((0, 3)), np.empty((0, 3)), np.empty(0), PB, UB, RB)
    for bad in (np.nan, np.inf, -1e51):
        X = PB.copy()
        X[1, 0] = bad
        with pytest.raises(NonFiniteError, match="PB"):
            g.pairwise(PA, UA, RA, X, UB, RB, out=out)
        r = RB.copy()
        r[0] = bad if bad != -1e51 else 1e51
        with pytest.raises(NonFiniteError, match="RB"):
            g.pairwise(PA, UA, RA, PB, UB, r, out=out)
    # a failed call leaves no NaN behind in a reused result: the next good call overwrites all
    g.pairwise(PA, UA, RA, PB, UB, RB, out=out)
    assert np.isfinite(out._buf).all()


def test_packed_and_query_forms_equal_the_six_array_form():
    import safecobot as sc

    rng = np.random.default_rng(5)
    m = sc.robots.iiwa14()
    A = sc.kinematics.capsule_table(m, rng.uniform(m.q_min, m.q_max))
    PB, UB = rng.uniform(-1, 1, (10, 3)), rng.uniform(-1, 1, (10, 3))
    RB = rng.uniform(0.05, 0.15, 10)
    B = sc.geometry.pack_capsules(PB, UB, RB)
    ref = sc.geometry.pairwise(A[:, :3], A[:, 3:6], A[:, 6], PB, UB, RB)
    packed = sc.geometry.pairwise_packed(A, B)
    query = sc.geometry.PairwiseQuery(len(m.capsules), 10)
    sc.kinematics.capsule_table(m, m.q_min * 0, out=query.a)  # fill in place ...
    query.a[:] = A  # ... then overwrite with the test configuration
    query.b[:] = B
    for res in (packed, query.run(), query.run()):
        np.testing.assert_array_equal(res.distances, ref.distances)
        assert res.index == ref.index and res.distance == ref.distance
        np.testing.assert_array_equal(res.normal, ref.normal)


def test_packed_and_query_forms_reject_bad_input():
    with pytest.raises(InputShapeError, match=r"\(k, 7\)"):
        sc.geometry.pairwise_packed(np.zeros((3, 6)), np.zeros((2, 7)))
    q = sc.geometry.PairwiseQuery(2, 3)
    q.a[:, 6] = 0.1
    q.b[:, 6] = 0.1
    q.b[:, 3] = 1.0
    q.a[1, 0] = np.nan
    with pytest.raises(NonFiniteError):
        q.run()
    q.a[1, 0] = 0.0
    q.b[0, 6] = -1.0
    with pytest.raises(InputValueError, match=r"B\[:, 6\] must be >= 0, got \[-1.0, 0.1, 0.1\]"):
        q.run()


def test_exact_ties_report_the_first_pair_in_row_major_order():
    # four identical capsules of B at the same distance from both capsules of A: (0, 0) wins
    PA = np.array([[0.0, 0, 0], [0.0, 0, 0]])
    UA = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    PB = np.tile([[0.0, 1.0, 0.0]], (4, 1))
    UB = np.tile([[1.0, 1.0, 0.0]], (4, 1))
    res = g.pairwise(PA, UA, np.full(2, 0.1), PB, UB, np.full(4, 0.1))
    assert res.index == (0, 0) and res.distance == pytest.approx(0.8)
    assert np.all(res.distances == res.distances[0, 0])
    # a strictly smaller one later in the matrix wins; -0.0 and 0.0 tie
    PB[2, 1] = 0.9
    UB[2, 1] = 0.9
    assert g.pairwise(PA, UA, np.full(2, 0.1), PB, UB, np.full(4, 0.1)).index == (0, 2)
    touching = g.pairwise(PA, UA, np.zeros(2), PB - [0, 1, 0], UB - [0, 1, 0], np.zeros(4))
    assert touching.index == (0, 0) and touching.distance == 0.0


def test_plain_and_preallocated_calls_are_bit_identical():
    rng = np.random.default_rng(55)
    for ka, kb in ((1, 1), (7, 10), (3, 17)):
        args = _sets(rng, ka, kb)
        plain = g.pairwise(*args)
        assert plain._buf.size == buffer_length.py_func(ka, kb)  # the fast path's own arithmetic
        out = g.PairwiseResult(ka, kb)
        g.pairwise(*args, out=out)
        np.testing.assert_array_equal(plain.distances, out.distances)
        assert plain.index == out.index and plain.shape == out.shape == (ka, kb)
        np.testing.assert_array_equal(plain.normal, out.normal)
        packed = g.pairwise_packed(g.pack_capsules(*args[:3]), g.pack_capsules(*args[3:]))
        np.testing.assert_array_equal(packed.distances, plain.distances)
        assert "PairwiseResult(shape=" in repr(plain)
