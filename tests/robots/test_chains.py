"""planar(n) and random_chain(n, seed)."""

import numpy as np
import pytest

import safecobot as sc
from safecobot.errors import ModelError
from safecobot.robots.inertia import principal_moments


def test_random_chain_links_differ_and_are_reproducible():
    a = sc.robots.random_chain(30, seed=7)
    b = sc.robots.random_chain(30, seed=7)
    c = sc.robots.random_chain(30, seed=8)
    np.testing.assert_array_equal(a.packed, b.packed)
    assert not np.allclose(a.packed, c.packed)
    # the reference C++ benchmark's defect: all links identical. Ours: all distinct.
    assert len(np.unique(np.round(a.mass, 12))) == 30
    assert len(np.unique(np.round(a.d, 12))) == 30


@pytest.mark.parametrize("n", [1, 2, 17, 40])
def test_random_chain_inertias_are_physical(n):
    m = sc.robots.random_chain(n, seed=n)
    for I in m.inertia:
        lam = principal_moments(I)
        assert lam[0] > 0 and lam[0] + lam[1] >= lam[2]
    assert ((m.mass >= 0.1) & (m.mass <= 1.0)).all()


def test_planar_arm_geometry():
    m = sc.robots.planar(5, link_length=0.2)
    T = sc.kinematics.tcp_pose(m, np.zeros(5))
    np.testing.assert_allclose(T[:3, 3], [1.0, 0, 0], atol=1e-12)
    q = np.full(5, 0.1)
    T = sc.kinematics.tcp_pose(m, q)
    angles = np.cumsum(q)
    np.testing.assert_allclose(T[:2, 3], [0.2 * np.cos(angles).sum(), 0.2 * np.sin(angles).sum()], atol=1e-12)
    assert T[2, 3] == pytest.approx(0.0)
    assert len(m.capsules) == 5


@pytest.mark.parametrize("bad", [0, -3, 2.5])
def test_bad_sizes_are_refused(bad):
    with pytest.raises(ModelError):
        sc.robots.random_chain(bad)
    with pytest.raises(ModelError):
        sc.robots.planar(bad)
