"""The hyper-redundant planar test of thesis sec. 3.4.3 (Fig. 3.23): arm, circles and goal from a seed."""

from __future__ import annotations

import numpy as np

from ...errors import InputValueError
from .potentials import PotentialParams
from .solver import run
from .world import PlanarWorld


def planar_world(
    seed: int = 0,
    n: int = 15,
    n_obstacles: int = 10,
    link_length: float = 0.1,
    link_radius: float = 0.005,
    start_obstacles: int = 0,
) -> PlanarWorld:
    """The thesis' planar test (Fig. 3.23) drawn from ``numpy.random.default_rng(seed)``.

    The arm starts vertically straight. The goal lies 55-80 % of the reach away from the base,
    30-70 deg off the vertical to either side. The circles (radius 3-7 cm) are scattered around
    the path the arm would sweep with no obstacles (the obstacle-free Newton run), 2-15 cm off
    it, so that the arm has to bend around them, at least 10 cm from the start configuration and
    the goal and 4 cm apart from each other: a path to the goal exists by construction, and the
    repulsion (influence distance ``PotentialParams.rho1``) acts along most of the way.

    ``start_obstacles`` of the circles (0 by default: the scene above) instead stand beside the
    straight start configuration, 2.5-5 cm from the arm's surface, at 0.2-1.3 m up the arm and on
    either side, where the obstacle-free path still clears them by at least 2 cm: the arm starts
    among obstacles, as an arm parked beside a cell's fixtures does (scene "cluttered-start", the
    default of ``safecobot run newton-planar``).
    """
    if n < 2 or n_obstacles < 0 or not 0 <= start_obstacles <= n_obstacles:
        raise InputValueError(
            f"planar_world: need n >= 2, n_obstacles >= 0 and 0 <= start_obstacles <= n_obstacles, got n={n},"
            f" n_obstacles={n_obstacles}, start_obstacles={start_obstacles}"
        )
    rng = np.random.default_rng(seed)
    reach = n * link_length
    side = rng.choice([-1.0, 1.0])
    ang = np.pi / 2 - side * np.deg2rad(rng.uniform(30.0, 70.0))
    dist = reach * rng.uniform(0.55, 0.8)
    goal = dist * np.array([np.cos(ang), np.sin(ang)])
    q0 = np.zeros(n)
    q0[0] = np.pi / 2
    free = PlanarWorld(n, link_length, link_radius, np.zeros((0, 3)), goal, q0)
    sweep = _free_sweep(free)
    start = free.points(q0)
    obs: list[tuple[float, float, float]] = []

    def path_gap(c, r):  # smallest surface distance of the obstacle-free path to circle (c, r)
        return min(float(np.min(_seg_dist(P, c))) for P in sweep) - r - link_radius

    def apart(c, r):
        return all(np.hypot(c[0] - x, c[1] - y) >= r + rr + 0.04 for x, y, rr in obs)

    def beside_start():  # 2.5-5 cm beside the straight start arm (x = 0), the free path 2 cm clear
        r = rng.uniform(0.03, 0.07)
        gap = rng.uniform(0.025, 0.05)
        up = rng.uniform(0.2, 1.3) * reach / 1.5
        c = np.array([rng.choice([-1.0, 1.0]) * (link_radius + gap + r), up])
        return c, r, path_gap(c, r) >= 0.02

    def off_the_path():  # 2-15 cm off the free path, 10 cm clear of the start arm and the goal
        r = rng.uniform(0.03, 0.07)
        off = rng.uniform(0.02, 0.15)
        a = np.pi / 2 - side * rng.uniform(-np.deg2rad(10.0), np.deg2rad(100.0))
        rad = rng.uniform(0.2, 1.0) * reach
        c = rad * np.array([np.cos(a), np.sin(a)])
        ok = (
            off <= path_gap(c, r) <= off + 0.05
            and np.min(_seg_dist(start, c)) >= r + 0.10
            and np.linalg.norm(c - goal) >= r + 0.10
        )
        return c, r, ok

    tries = 0
    while len(obs) < n_obstacles:
        near_start = len(obs) < start_obstacles
        tries += 1
        if tries > 200000:
            hint = " beside the start; use fewer" if near_start else "; use fewer or a smaller arm"
            raise InputValueError(f"planar_world: could not place the circles{hint}")
        c, r, ok = beside_start() if near_start else off_the_path()
        if ok and apart(c, r):
            obs.append((float(c[0]), float(c[1]), float(r)))
    return PlanarWorld(n, link_length, link_radius, np.array(obs).reshape(-1, 3), goal, q0, seed)


#: The gains of the obstacle-free sweep a world is built around, spelled out so that a world
#: depends on its seed alone, not on the solver's defaults (PotentialParams may change).
_SWEEP_PARAMS = PotentialParams(
    k_att=1.0,
    k_rep=1.0e-2,
    rho0=0.01,
    rho1=0.06,
    k_lim=1.0e-3,
    lim_rho1=0.3,
    q_min=float(np.deg2rad(-170.0)),
    q_max=float(np.deg2rad(170.0)),
    k_self=2.0e-5,
    self_rho1=0.04,
    eps=2.0,
    lambda_max=2.0,
)


def _free_sweep(world: PlanarWorld) -> list[np.ndarray]:
    """Joint positions of every iterate of the obstacle-free damped Newton run (alpha 0.1).

    The run uses its own gains (``_SWEEP_PARAMS``: k_att 1, eps = lambda_max = 2), so that a world
    depends on its seed alone and not on the solver's default gains.
    """
    res = run(world, "newton", 0.1, _SWEEP_PARAMS, tol=0.005, max_iter=400, record=True)
    return [world.points(q) for q in res.Q]


def _seg_dist(P: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance of point c to each segment P[i] - P[i+1]."""
    a, b = P[:-1], P[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", c - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * d - c, axis=1)


__all__ = ["planar_world"]
