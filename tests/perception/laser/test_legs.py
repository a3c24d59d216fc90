"""Leg candidates: exact centres on analytic circles, minima split, merged blobs, hidden slivers,
size limits, and the whole kernel chain against the numpy reference on twin scans."""

import math

import laser_reference as R
import laser_scenes as S
import numpy as np
import pytest

from safecobot.perception.laser import KIND_LEG, KIND_MERGED, LaserConfig, LaserPipeline, find_legs

ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 811)
DTH = ANGLES[1] - ANGLES[0]
RHO = LaserConfig().leg_radius_m


def _at(r, bearing_deg):
    b = math.radians(bearing_deg)
    return np.array([r * math.cos(b), r * math.sin(b)])


@pytest.mark.parametrize("dist", [0.8, 2.0, 3.0, 4.5])
@pytest.mark.parametrize("method,tol", [("circle_fit", 1e-6), ("silhouette", None), ("minimum", None)])
def test_one_noise_free_leg_is_centred(dist, method, tol):
    c = _at(dist, 7.3)
    r = R.circle_scan(ANGLES, c, RHO)
    legs = find_legs(r, ANGLES, LaserConfig(leg_centre=method))
    assert len(legs) == 1 and legs.kind[0] == KIND_LEG
    err = np.linalg.norm(legs.xy[0] - c)
    # the silhouette's edges are known to half a beam; the minimum's angle to half a beam, and
    # its range is pushed back by eq. 3.12 averaging the curved front (5 beams span a whole calf at 4.5 m)
    bound = {"silhouette": 0.6 * dist * DTH + 1e-3, "minimum": 0.6 * dist * DTH + 0.006 * dist}
    assert err < (tol if tol is not None else bound[method])


def test_silhouette_and_circle_fit_beat_the_thesis_minimum_in_noise(rng):
    errs = {m: [] for m in ("minimum", "circle_fit", "silhouette")}
    for _ in range(150):
        c = _at(rng.uniform(1.0, 3.5), rng.uniform(-60, 60))
        r = R.circle_scan(ANGLES, c, RHO, noise=0.02, rng=rng)
        for m in errs:
            legs = find_legs(r, ANGLES, LaserConfig(leg_centre=m))
            errs[m].append(np.linalg.norm(legs.xy[0] - c) if len(legs) == 1 else np.inf)
    rms = {m: math.sqrt(np.mean(np.square(e))) for m, e in errs.items()}
    assert rms["silhouette"] < 0.6 * rms["minimum"] and rms["circle_fit"] < rms["minimum"]
    assert rms["silhouette"] < 0.015


def test_two_touching_legs_give_two_centres():
    c1, c2 = _at(2.0, 0.0) + [0, -RHO], _at(2.0, 0.0) + [0, RHO + 0.001]  # side by side, touching
    r = R.circle_scan(ANGLES, [c1, c2], [RHO, RHO])
    legs = find_legs(r, ANGLES)
    # eq. 3.12 fills in the narrow cusp between them, so they come as the two halves of a blob
    assert len(legs) == 2 and set(legs.kind.tolist()) <= {KIND_LEG, KIND_MERGED}
    got = sorted(legs.xy.tolist(), key=lambda p: p[1])
    np.testing.assert_allclose(got, [c1, c2], atol=0.01)


def test_minima_split_at_the_deepest_ridge(rng):
    from safecobot.perception.laser import _kernels as K

    idx = np.arange(60)
    prof = 2.0 + 0.0004 * (idx - 15) ** 2  # two legs' fronts at beams 15 and 45 ...
    prof = np.minimum(prof, 2.05 + 0.0004 * (idx - 45) ** 2)
    labels = np.zeros(60, np.int64)
    k = K.find_split(prof, labels, 0, 0, 59, RHO, 0.0058, 0.03)
    assert k == int(np.argmax(prof[15:46])) + 15  # ... split where they meet
    assert K.find_split(prof, labels, 0, 0, 59, RHO, 0.0058, 0.5) == -1  # not deep enough
    for _ in range(50):
        noisy = prof + rng.normal(0, 0.01, 60)
        labels = np.where(rng.random(60) < 0.1, -1, 0)
        sel = np.flatnonzero(labels == 0)
        assert K.find_split(noisy, labels, 0, sel[0], sel[-1], RHO, 0.0058, 0.03) == R.find_split(
            noisy, sel, RHO, 0.0058, 0.03
        )


def test_an_unsplittable_wide_blob_is_reported_as_two_partnered_halves():
    c = _at(2.0, 5.0)
    r = R.circle_scan(ANGLES, c, 0.14)  # one convex blob 0.28 m wide: no ridge inside
    legs = find_legs(r, ANGLES)
    assert len(legs) == 2 and (legs.kind == KIND_MERGED).all()
    assert legs.partner.tolist() == [1, 0]
    np.testing.assert_allclose(legs.xy.mean(axis=0), c, atol=0.08)


def test_a_sliver_of_a_leg_hidden_behind_the_other_is_a_leg_centred_from_its_free_edge():
    near = _at(1.5, 0.0)
    far = _at(1.9, 0.0) + [0.0, 0.07]  # most of it behind the near leg: 4 beams visible
    r = R.circle_scan(ANGLES, [near, far], [RHO, RHO])
    legs = find_legs(r, ANGLES)
    assert len(legs) == 2
    assert legs.width.min() < LaserConfig().leg_width_min_m  # too narrow for a leg of its own
    d = np.linalg.norm(legs.xy[:, None, :] - np.array([near, far])[None], axis=2).min(axis=0)
    assert d.max() < 0.01


def test_size_limits_reject_thin_posts_and_walls():
    cfg = LaserConfig()
    r = R.circle_scan(ANGLES, [_at(1.5, -20), _at(1.5, 20)], [0.015, 0.5])  # 3 cm post, 1 m drum
    assert len(find_legs(r, ANGLES, cfg)) == 0
    assert cfg.leg_width_min_m < 2 * RHO < cfg.leg_width_max_m < cfg.merged_width_max_m


def test_clusters_bridge_dropouts_but_not_background_beams():
    c = _at(2.0, 0.0)
    r = R.circle_scan(ANGLES, c, RHO, far=6.0)
    hit = np.flatnonzero(r < 5.0)
    holed = r.copy()
    holed[hit[4]] = 0.0  # a dropout inside the leg
    assert len(find_legs(holed, ANGLES)) == 1
    cut = r.copy()
    cut[hit[4:6]] = 6.0  # two beams through to the wall: two pieces, too narrow
    assert len(find_legs(cut, ANGLES)) != 1


@pytest.fixture(scope="module")
def walking_frames():
    return S.walking(2.0, path_m=2.0)[1] + S.two_people()[1][::3]


@pytest.mark.parametrize("method", ["silhouette", "circle_fit", "minimum"])
def test_kernel_chain_equals_numpy_reference_on_twin_scans(walking_frames, method):
    cfg = LaserConfig(leg_centre=method)
    angles = walking_frames[0].scan.angles
    pipe = LaserPipeline(angles, cfg)
    n = angles.size
    state, age = np.zeros(n), np.zeros(n)
    bg = np.full(n, np.inf)
    t = 0.0
    for f in walking_frames:
        t += 1 / 15
        det = pipe.process(f.scan.ranges, t)
        table, r_t, r_s, fg, n_valid, n_fg, state, age = R.scan_candidates(f.scan.ranges, angles, cfg, bg, state, age)
        np.testing.assert_allclose(pipe.filtered_ranges, r_t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(pipe.smoothed_ranges, r_s, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(pipe.foreground, fg > 0)
        assert (det.n_valid_beams, det.n_foreground_beams) == (n_valid, n_fg)
        got = pipe.candidate_table
        assert got.shape == table.shape
        np.testing.assert_allclose(got[:, 2:], table[:, 2:], rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[:, :2], table[:, :2], rtol=0, atol=1e-6 if method == "circle_fit" else 1e-8)
