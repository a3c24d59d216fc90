"""Generic chains: a planar arm and random serial chains for tests and benchmarks."""

from __future__ import annotations

import numpy as np

from ..errors import ModelError
from .inertia import random_inertia
from .model import Capsule, RobotModel


def _check_n(n: int) -> int:
    if int(n) != n or n < 1:
        raise ModelError(f"number of joints must be an integer >= 1, got {n}")
    return int(n)


def planar(n: int, link_length: float = 0.1, link_mass: float = 1.0, radius: float = 0.02) -> RobotModel:
    """Planar arm of n revolute joints about parallel z axes, moving in the base xy plane.

    Each link is a solid cylinder of ``link_length`` [m], ``link_mass`` [kg] and ``radius`` [m]
    along its frame's x axis; joint 1 sits at the base origin and the TCP at the tip of link n.
    Joint limits are +-170 deg, speeds 2 rad/s. One capsule of ``radius`` covers each link.
    """
    n = _check_n(n)
    if link_length <= 0 or link_mass <= 0 or radius <= 0:
        raise ModelError("planar(): link_length, link_mass and radius must be > 0")
    L, m, r = float(link_length), float(link_mass), float(radius)
    a = np.concatenate([[0.0], np.full(n - 1, L)])
    com = np.tile([L / 2, 0.0, 0.0], (n, 1))
    i_axial, i_trans = m * r * r / 2, m * (3 * r * r + L * L) / 12
    inertia = np.tile(np.diag([i_axial, i_trans, i_trans]), (n, 1, 1))
    tool = np.eye(4)
    tool[0, 3] = L
    caps = tuple(Capsule(i + 1, np.zeros(3), np.array([L, 0.0, 0.0]), r, f"link{i + 1}") for i in range(n))
    lim = np.deg2rad(170.0)
    return RobotModel.from_dh(
        np.zeros(n),
        a,
        np.zeros(n),
        np.full(n, m),
        com,
        inertia,
        q_min=np.full(n, -lim),
        q_max=np.full(n, lim),
        qd_max=np.full(n, 2.0),
        tau_max=np.full(n, 100.0 * n),
        tool=tool,
        capsules=caps,
        name=f"planar{n}",
    )


def random_chain(n: int, seed: int = 0) -> RobotModel:
    """Random n-joint chain drawn from ``numpy.random.default_rng(seed)``.

    As in the thesis' benchmark set-up (sec. 5.1.4): a, d and the COM coordinates uniform in
    [0, 1] m, masses uniform in [0.1, 1] kg, twists uniform in [-pi, pi] rad, inertias with random
    principal axes and moments of order 0.5 kg m^2 that satisfy the triangle inequality. Every
    link differs (the reference C++ benchmark reseeded per draw and built 30 identical links).
    """
    n = _check_n(n)
    rng = np.random.default_rng(seed)
    alpha = rng.uniform(-np.pi, np.pi, n)
    a = rng.uniform(0.0, 1.0, n)
    d = rng.uniform(0.0, 1.0, n)
    mass = rng.uniform(0.1, 1.0, n)
    com = rng.uniform(0.0, 1.0, (n, 3))
    inertia = np.array([random_inertia(rng, 0.5) for _ in range(n)])
    return RobotModel.from_dh(alpha, a, d, mass, com, inertia, name=f"random{n}-seed{seed}", capsule_radius=0.05)
