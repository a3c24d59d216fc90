"""Eqs. 3.23-3.28 against direct evaluation of the thesis formulas, regime boundaries included."""

from __future__ import annotations

import math

import numpy as np
import pytest

from safecobot.control import AvoidanceConfig
from safecobot.control import repulsion as R

CFG = AvoidanceConfig()


def thesis_d0(v_rel, d1, cv):  # eq. 3.26, written out
    return d1 - cv * v_rel if v_rel < 0 else d1


def thesis_v_rep1(d_min, d0, d_cr, k1):  # eq. 3.25 (inside d_cr: our saturation, +inf before the cap)
    if d_min - d_cr >= d0:
        return 0.0
    if d_min - d_cr <= 0:
        return math.inf
    return k1 * (d0 / (d_min - d_cr) - 1.0)


def thesis_c(d_min, l1, l2):  # eq. 3.28
    if d_min <= l1:
        return 1.0
    if d_min >= l2:
        return 0.0
    return (1.0 + math.cos(math.pi * (d_min - l1) / (l2 - l1))) / 2.0


def thesis_v_rep2(v_rel, c, k2):  # eq. 3.27
    return -c * k2 * v_rel if v_rel < 0 else 0.0


def test_direction_is_unit_from_human_to_robot():
    s = R.repulsion_direction([1.0, 2.0, 3.0], [1.0, 2.0, 1.0])
    np.testing.assert_allclose(s, [0, 0, 1])
    rng = np.random.default_rng(3)
    r1, r2 = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    s = R.repulsion_direction(r1, r2)
    np.testing.assert_allclose(s, (r1 - r2) / np.linalg.norm(r1 - r2, axis=1)[:, None], rtol=1e-15)
    np.testing.assert_array_equal(R.repulsion_direction([1, 1, 1], [1, 1, 1]), [0, 0, 0])


def test_relative_velocity_negative_when_approaching():
    s = np.array([0.0, 0.0, 1.0])  # robot above the human
    assert R.relative_velocity([0, 0, -0.2], [0, 0, 0], s) == pytest.approx(-0.2)  # robot moves down onto it
    assert R.relative_velocity([0, 0, 0], [0, 0, 0.3], s) == pytest.approx(-0.3)  # human moves up into it
    assert R.relative_velocity([0.5, 0, 0.1], [0.2, 0, 0.3], s) == pytest.approx(-0.2)


@pytest.mark.parametrize("v_rel", [-2.0, -0.5, -1e-12, 0.0, 1e-12, 0.7])
def test_influence_distance_eq_3_26(v_rel):
    assert R.influence_distance(v_rel, 0.1, 0.35) == pytest.approx(thesis_d0(v_rel, 0.1, 0.35), abs=1e-15)


def test_influence_distance_is_continuous_and_grows_with_approach_speed():
    v = np.linspace(-2, 1, 3001)
    d0 = R.influence_distance(v, CFG.d1, CFG.c_v)
    assert np.all(np.diff(d0) <= 0) and d0.min() == CFG.d1
    assert np.max(np.abs(np.diff(d0))) <= CFG.c_v * (v[1] - v[0]) + 1e-15


def test_distance_repulsion_eq_3_25_and_its_boundaries():
    d0, d_cr, k1 = 0.2, 0.05, 0.08
    grid = np.concatenate(
        [
            np.linspace(-0.1, 0.6, 701),
            [d_cr, d_cr + 1e-12, d_cr + d0, d_cr + d0 - 1e-12, d_cr + d0 + 1e-12, d_cr + d0 / 2],
        ]
    )
    got = R.distance_repulsion(grid, d0, d_cr, k1)
    want = np.array([thesis_v_rep1(d, d0, d_cr, k1) for d in grid])
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-17)
    # at the zone edge the thesis expression is 0 (continuous), at half the zone it is k1
    assert R.distance_repulsion(d_cr + d0, d0, d_cr, k1) == 0.0
    assert R.distance_repulsion(d_cr + d0 - 1e-9, d0, d_cr, k1) == pytest.approx(0.0, abs=1e-8)
    assert R.distance_repulsion(d_cr + d0 / 2, d0, d_cr, k1) == pytest.approx(k1)
    assert R.distance_repulsion(d_cr, d0, d_cr, k1) == np.inf and R.distance_repulsion(0.0, d0, d_cr, k1) == np.inf
    inside = grid[(grid > d_cr) & (grid < d_cr + d0)]
    assert np.all(np.diff(R.distance_repulsion(np.sort(inside), d0, d_cr, k1)) < 0)  # monotone in the zone


def test_proximity_blend_eq_3_28_and_its_boundaries():
    l1, l2 = 0.15, 0.5
    grid = np.concatenate([np.linspace(0.0, 0.7, 701), [l1, l1 + 1e-12, l2, l2 - 1e-12]])
    np.testing.assert_allclose(R.proximity_blend(grid, l1, l2), [thesis_c(d, l1, l2) for d in grid], atol=1e-15)
    assert R.proximity_blend(l1, l1, l2) == 1.0 and R.proximity_blend(l2, l1, l2) == 0.0
    assert R.proximity_blend((l1 + l2) / 2, l1, l2) == pytest.approx(0.5)
    # continuous at both ends (raised cosine has zero slope there)
    assert R.proximity_blend(l1 + 1e-6, l1, l2) == pytest.approx(1.0, abs=1e-9)
    assert R.proximity_blend(l2 - 1e-6, l1, l2) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("v_rel,c", [(-0.4, 1.0), (-0.4, 0.3), (0.0, 1.0), (1e-12, 1.0), (-1e-12, 1.0), (0.5, 0.2)])
def test_velocity_repulsion_eq_3_27(v_rel, c):
    assert R.velocity_repulsion(v_rel, c, 0.5) == pytest.approx(thesis_v_rep2(v_rel, c, 0.5), abs=1e-16)


def test_repulsion_amplitude_sums_caps_and_uses_the_velocity_zone():
    kw = {k: getattr(CFG, k) for k in ("d1", "c_v", "d_cr", "k1", "k2", "l1", "l2", "v_rep_max")}
    rng = np.random.default_rng(8)
    d = rng.uniform(-0.05, 0.7, 2000)
    v = rng.uniform(-1.5, 1.0, 2000)
    got = R.repulsion_amplitude(d, v, **kw)
    want = []
    for di, vi in zip(d, v):
        d0 = thesis_d0(vi, CFG.d1, CFG.c_v)
        total = thesis_v_rep1(di, d0, CFG.d_cr, CFG.k1) + thesis_v_rep2(vi, thesis_c(di, CFG.l1, CFG.l2), CFG.k2)
        want.append(min(total, CFG.v_rep_max))
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-16)
    assert np.all(got >= 0) and np.all(got <= CFG.v_rep_max)
    # approaching enlarges the zone: at d_min - d_cr = 1.5 d1 only an approaching human repels
    d_far = CFG.d_cr + 1.5 * CFG.d1
    assert R.repulsion_amplitude(d_far, 0.0, **kw) == 0.0
    assert R.repulsion_amplitude(d_far, -1.0, **kw) > 0.0
