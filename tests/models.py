"""The models every kinematics/dynamics test runs on, and random states for them."""

from __future__ import annotations

import numpy as np

import safecobot as sc

#: Random chains of 2..40 DoF (thesis sweep range) plus the two iiwas and a planar arm.
CHAIN_SIZES = (2, 3, 5, 8, 13, 21, 30, 40)


def _models():
    yield "iiwa14", sc.robots.iiwa14()
    yield "iiwa7-media-flange-tool", sc.robots.iiwa7("media_flange_touch_pneumatic", tool=_tool())
    yield "planar6", sc.robots.planar(6)
    for n in CHAIN_SIZES:
        yield f"random{n}", sc.robots.random_chain(n, seed=n)


def _tool():
    T = np.eye(4)
    c, s = np.cos(0.3), np.sin(0.3)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = [0.01, -0.02, 0.15]
    return T


MODELS = dict(_models())


def random_state(m, rng):
    """A random configuration inside the limits and random velocity/acceleration/torque vectors."""
    q = rng.uniform(m.q_min, m.q_max)
    return q, rng.normal(size=m.n), rng.normal(size=m.n), rng.normal(size=m.n)
