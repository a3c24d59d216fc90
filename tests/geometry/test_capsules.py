"""capsule_distance / segment_distance (geometry.capsules) against coal and the exact minimum."""

from __future__ import annotations

import numpy as np
import pytest
from capsule_cases import GEOMETRY_SETTINGS, degenerate_pair, scale_of, with_scale
from capsule_oracles import coal_capsule_distance, exact_d2
from hypothesis import given

import safecobot as sc
from safecobot.errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError

g = sc.geometry


def _check_result(r, p1, u1, r1, p2, u2, r2):
    assert np.isfinite(r.distance) and np.isfinite(r.point_1).all() and np.isfinite(r.point_2).all()
    assert abs(np.linalg.norm(r.normal) - 1.0) < 1e-12
    # closest points lie on their axes, and the distance is measured between them
    for c, p, u in ((r.point_1, p1, u1), (r.point_2, p2, u2)):
        s = u - p
        lam = 0.0 if s @ s == 0 else np.clip((c - p) @ s / (s @ s), 0, 1)
        assert np.linalg.norm(p + lam * s - c) <= 1e-12 * max(scale_of(p, u), 1e-300)
    assert r.distance == pytest.approx(np.linalg.norm(r.point_2 - r.point_1) - r1 - r2, abs=1e-15)


def test_against_coal_random_capsules():
    rng = np.random.default_rng(31)
    for _ in range(200):
        p1, u1, p2, u2 = rng.uniform(-1.5, 1.5, (4, 3))
        r1, r2 = rng.uniform(0.01, 0.4, 2)
        r = g.capsule_distance(p1, u1, r1, p2, u2, r2)
        _check_result(r, p1, u1, r1, p2, u2, r2)
        assert r.distance == pytest.approx(coal_capsule_distance(p1, u1, r1, p2, u2, r2), abs=1e-7)
        if r.distance > 1e-6:  # the normal points from capsule 1 to capsule 2
            np.testing.assert_allclose(r.normal, (r.point_2 - r.point_1) / np.linalg.norm(r.point_2 - r.point_1))


@GEOMETRY_SETTINGS
@given(degenerate_pair())
def test_degenerate_pairs_exact(case):
    kind, p1, u1, p2, u2, L = with_scale(case)
    r = g.capsule_distance(p1, u1, 0.25, p2, u2, 0.5)
    _check_result(r, p1, u1, 0.25, p2, u2, 0.5)
    # closest points and a directly evaluated distance: exact to rounding, whatever the configuration
    assert abs(r.distance + 0.75 - np.sqrt(exact_d2(p1, u1, p2, u2))) <= 4e-12 * L, kind
    swapped = g.capsule_distance(p2, u2, 0.5, p1, u1, 0.25)
    assert abs(swapped.distance - r.distance) <= 4e-12 * L


def test_signed_distance_and_documented_normals():
    # overlap: negative, its magnitude is the penetration depth
    r = g.capsule_distance([0, 0, 0], [1, 0, 0], 0.2, [0.5, 0.3, 0], [0.5, 0.3, 1], 0.2)
    assert r.distance == pytest.approx(-0.1) and np.allclose(r.normal, [0, 1, 0])
    # crossing axes: the common perpendicular, turned towards the second capsule's midpoint
    r = g.capsule_distance([0, 0, 0], [2, 0, 0], 0.1, [1, -1, 0], [1, 1, 0], 0.1)
    assert r.distance == pytest.approx(-0.2) and np.allclose(r.normal, [0, 0, 1])
    # collinear axes touching end to end: along the axis, from 1 to 2
    r = g.capsule_distance([0, 0, 0], [1, 0, 0], 0.0, [1, 0, 0], [3, 0, 0], 0.0)
    assert r.distance == 0.0 and np.allclose(r.normal, [1, 0, 0])
    # two spheres at the same centre
    r = g.capsule_distance([1, 2, 3], [1, 2, 3], 0.1, [1, 2, 3], [1, 2, 3], 0.3)
    assert r.distance == pytest.approx(-0.4) and np.allclose(r.normal, [0, 0, 1])
    assert g.segment_distance([0, 0, 0], [1, 0, 0], [0, 2, 0], [1, 2, 0]) == 2.0


def test_bad_inputs_raise_typed_errors():
    ok = ([0, 0, 0], [1, 0, 0], 0.1, [0, 1, 0], [1, 1, 0], 0.1)
    g.capsule_distance(*ok)
    with pytest.raises(InputShapeError):
        g.capsule_distance([0, 0], *ok[1:])
    with pytest.raises(InputValueError, match=r"r2 must be >= 0, got \[-0.1\]"):
        g.capsule_distance(*ok[:5], -0.1)
    with pytest.raises(InputTypeError):
        g.capsule_distance(*ok[:2], "wide", *ok[3:])
    with pytest.raises(InputTypeError):
        g.capsule_distance("abc", *ok[1:])
    for bad in (np.nan, np.inf, 1e60):
        with pytest.raises(NonFiniteError):
            g.capsule_distance([0, bad, 0], *ok[1:])
        with pytest.raises(NonFiniteError):
            g.capsule_distance(*ok[:2], bad, *ok[3:])
    with pytest.raises(ValueError):  # typed errors are ValueErrors too
        g.capsule_distance(*ok[:3], [0, 1, 0, 0], *ok[4:])
