"""Pairing and tracking: the compiled Hungarian method and leg pairing against scipy / brute force,
the compiled tracker against its plain-Python reference on twin scenes, the tracker wrapper."""

import laser_scenes as S
import numpy as np
import pytest
from reference_tracker import ReferenceTracker, pair_reference
from scipy.optimize import linear_sum_assignment

from safecobot.errors import InputShapeError, NonFiniteError
from safecobot.perception.laser import LaserConfig, LaserPipeline, PeopleTracker, pair_legs
from safecobot.perception.laser import _kernels as K
from safecobot.perception.laser import _track_kernels as T


@pytest.mark.parametrize("shape", [(1, 1), (3, 6), (6, 3), (5, 5), (12, 8), (2, 20)])
def test_hungarian_finds_scipys_optimum(rng, shape):
    for _ in range(20):
        cost = rng.uniform(0.0, 1.0, shape)
        cost[rng.random(shape) < 0.4] = T.BIG  # forbidden pairs, as the tracker builds them
        col = np.empty(shape[0], np.int64)
        total = T.hungarian(cost, col)
        rows, cols = linear_sum_assignment(cost)
        assert total == pytest.approx(cost[rows, cols].sum(), rel=1e-12)
        assigned = col[col >= 0]
        assert len(set(assigned.tolist())) == assigned.size == min(shape)
        assert total == pytest.approx(sum(cost[i, c] for i, c in enumerate(col) if c >= 0), rel=1e-12)


@pytest.mark.parametrize("m", [0, 1, 2, 3, 5, 8, 11])
def test_leg_pairing_is_the_global_optimum(rng, m):
    for _ in range(15):
        xy = rng.uniform(0.0, 2.0, (m, 2))
        np.testing.assert_array_equal(pair_legs(xy, 0.8), pair_reference(xy, 0.8))


def test_leg_pairing_is_not_greedy():
    # greedy would pair the closest two (b, c) and leave a and d single; the optimum pairs a-b and c-d
    xy = np.array([[0.0, 0.0], [0.7, 0.0], [1.2, 0.0], [1.9, 0.0]])
    assert pair_legs(xy, 0.8).tolist() == [1, 0, 3, 2]


def test_many_legs_are_paired_greedily_by_distance(rng):
    xy = rng.uniform(0.0, 4.0, (K.EXACT_PAIRING_MAX + 6, 2))
    partner = pair_legs(xy, 0.8)
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    want = np.full(len(xy), -1)
    for f in np.argsort(d, axis=None, kind="stable"):
        i, j = divmod(int(f), len(xy))
        if i < j and d[i, j] <= 0.8 and want[i] < 0 and want[j] < 0:
            want[i], want[j] = j, i
    np.testing.assert_array_equal(partner, want)
    ok = partner >= 0
    assert (partner[partner[ok]] == np.flatnonzero(ok)).all()


def test_pairing_rejects_bad_input():
    with pytest.raises(InputShapeError):
        pair_legs(np.zeros((3, 3)))
    with pytest.raises(NonFiniteError):
        pair_legs([[0.0, np.nan], [1.0, 1.0]])


@pytest.mark.parametrize("scene", ["two_people", "radial_with_occlusion"])
def test_compiled_tracker_equals_the_python_reference(scene):
    sc, frames = getattr(S, scene)()
    pipe = LaserPipeline(sc.scanner.angles, LaserConfig(), scanner_in_base=sc.pose)
    ref = ReferenceTracker(LaserConfig())
    compared = 0
    for i, f in enumerate(frames):
        if i % 7 == 3:
            continue  # missed scans: longer dt
        det = pipe.process(f.scan.ranges, f.t)
        reported = ref.update(pipe.candidate_table, f.t)
        live = pipe.tracker.tracks
        assert len(live) == len(ref.tracks)
        for row, tr in zip(live, ref.tracks):
            np.testing.assert_allclose(
                row[[T.T_X, T.T_Y, T.T_VX, T.T_VY, T.T_P11, T.T_CONF]],
                [tr.x, tr.y, tr.vx, tr.vy, tr.p11, tr.confidence],
                rtol=0,
                atol=1e-9,
            )
            np.testing.assert_allclose(row[[T.T_LAX, T.T_LAY, T.T_LBX, T.T_LBY]], [*tr.la, *tr.lb], atol=1e-9)
            assert (int(row[T.T_ID]), int(row[T.T_SEEN]), int(row[T.T_NL])) == (tr.id, tr.legs_seen, len(tr.legs))
        assert sorted(p.track_id for p in det.people) == sorted(tr.id for tr in reported)
        compared += len(live)
    assert compared > 50


def test_tracker_wrapper_reports_confirmed_tracks_and_resets():
    cfg = LaserConfig()
    tr = PeopleTracker(cfg)
    cand = np.zeros((2, K.N_COLS))
    cand[:, K.C_KIND] = K.KIND_LEG
    cand[:, K.C_PARTNER] = -1
    cand[0, [K.C_X, K.C_Y]] = 2.0, 0.1
    cand[1, [K.C_X, K.C_Y]] = 2.0, -0.1
    assert tr.update(cand, 0.0) == [] and tr.n == 1  # tentative
    tr.update(cand, 0.1)
    assert tr.update(cand, 0.2) == [0]  # confirmed on the third scan
    assert tr.tracks[0, T.T_ID] == 1
    np.testing.assert_allclose(tr.tracks[0, [T.T_X, T.T_Y]], [2.0, 0.0], atol=1e-12)
    none = np.zeros((0, K.N_COLS))
    for k in range(8):  # coasting, then dropped after max_coast_s
        rows = tr.update(none, 0.3 + 0.1 * k)
    assert rows == [] and tr.n == 0
    tr.reset()
    tr.update(cand, 5.0), tr.update(cand, 5.1), tr.update(cand, 5.2)
    assert tr.tracks[0, T.T_ID] == 2  # ids are never reused
