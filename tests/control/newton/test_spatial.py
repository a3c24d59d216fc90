"""The 3-D Newton potential of the iiwa: gradient, Gauss-Newton Hessian and TCP Jacobian against oracles."""

import numpy as np
import pytest

from safecobot import geometry, kinematics, robots
from safecobot.control.newton import SpatialParams, SpatialPotential
from safecobot.errors import ConfigurationError, InputShapeError, InputValueError, NonFiniteError

MODEL = robots.iiwa14("media_flange_electric")
Q = np.array([0.3, 0.7, -0.2, -1.3, 0.4, 0.9, 0.1])  # generic: no capsule parallel to an obstacle
OBSTACLES = np.array([[0.62, -0.25, 0.05, 0.55, 0.10, 0.75, 0.05], [0.15, 0.45, 0.55, 0.45, 0.30, 0.35, 0.06]])
PLANES = np.array([[0.0, 0.0, 1.0, 0.0]])
P = SpatialParams()


def _goal():
    return kinematics.tcp_pose(MODEL, Q)[:3, 3] + np.array([0.1, -0.15, 0.05])


def _phi(rho, k, rho0, rho1):
    """eq. (3.41) minus its tangent at rho1: (u, du/drho, d2u/drho2)."""
    w = rho1 - rho0
    e = rho - rho0
    return k / e - k / w + k / w**2 * (rho - rho1), -k / e**2 + k / w**2, 2 * k / e**3


def _reference(q, goal, obstacles, planes, p=P):
    """Plain numpy: u, g, Gauss-Newton H from safecobot.geometry closest points and kinematics.jacobian."""
    n = MODEL.n
    T = kinematics.tcp_pose(MODEL, q)
    J = kinematics.jacobian(MODEL, q)[:3]
    e = T[:3, 3] - goal
    u = 0.5 * p.k_att * e @ e
    g = J.T @ (p.k_att * e)
    H = p.k_att * J.T @ J
    frames = kinematics.link_frames(MODEL, q)
    table = kinematics.capsule_table(MODEL, q)

    def add(link, point, rho, nrm):
        nonlocal u, g, H
        if rho > p.rho1:
            return
        uk, d1, d2 = _phi(rho, p.k_rep, p.rho0, p.rho1)
        local = np.linalg.solve(frames[link - 1], np.r_[point, 1.0])[:3]
        Jp = kinematics.jacobian(MODEL, q, link=link, point=local)[:3]
        u += uk
        g = g + Jp.T @ (d1 * nrm)
        H = H + d2 * Jp.T @ np.outer(nrm, nrm) @ Jp

    for c, cap in enumerate(MODEL.capsules):
        if cap.link == 0:
            continue
        for ob in obstacles:
            r = geometry.capsule_distance(table[c, :3], table[c, 3:6], table[c, 6], ob[:3], ob[3:6], ob[6])
            add(cap.link, r.point_1, r.distance, -r.normal)
        if cap.link >= 2:
            for pl in planes:
                for end in (table[c, :3], table[c, 3:6]):
                    add(cap.link, end, pl[:3] @ end - pl[3] - table[c, 6], pl[:3])
    for a in range(n):
        for rho, sg in ((q[a] - MODEL.q_min[a], 1.0), (MODEL.q_max[a] - q[a], -1.0)):
            if rho <= p.lim_rho1:
                uk, d1, d2 = _phi(rho, p.k_lim, 0.0, p.lim_rho1)
                u += uk
                g[a] += sg * d1
                H[a, a] += d2
    return u, g, H


def test_kernel_matches_numpy_reference_with_capsules_planes_and_limits():
    pot = SpatialPotential(MODEL)
    q = Q.copy()
    q[3] = MODEL.q_min[3] + 0.1  # a joint-limit term active too
    ev = pot.evaluate(q, _goal(), OBSTACLES, PLANES)
    u, g, H = _reference(q, _goal(), OBSTACLES, PLANES)
    assert ev.active_pairs >= 3
    assert ev.u == pytest.approx(u, rel=1e-10)
    np.testing.assert_allclose(ev.g, g, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ev.H, H, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(ev.tcp_jacobian, kinematics.jacobian(MODEL, q)[:3], atol=1e-14)
    assert np.all(np.linalg.eigvalsh(ev.H) > -1e-9)  # Gauss-Newton: positive semi-definite


def test_gradient_matches_finite_differences_of_the_potential():
    """(3.39) is exact: the closest points minimise the distance, so their motion drops out."""
    pot = SpatialPotential(MODEL)
    goal = _goal()
    ev = pot.evaluate(Q, goal, OBSTACLES, PLANES)
    h = 1e-7
    gfd = np.array(
        [
            (pot.evaluate(Q + h * e, goal, OBSTACLES, PLANES).u - pot.evaluate(Q - h * e, goal, OBSTACLES, PLANES).u)
            / (2 * h)
            for e in np.eye(MODEL.n)
        ]
    )
    np.testing.assert_allclose(ev.g, gfd, rtol=1e-5, atol=1e-6 * np.abs(gfd).max())


def test_repulsion_is_c1_at_rho1_and_finite_inside_rho0():
    pot = SpatialPotential(MODEL, SpatialParams(k_att=0.0, k_lim=0.0))
    goal = np.zeros(3)
    tcp = kinematics.tcp_pose(MODEL, Q)[:3, 3]
    wrist_r = MODEL.capsules[-1].radius

    def at(gap):  # a small ball below... beside the TCP at surface distance ``gap``
        c = tcp + np.array([0.0, gap + wrist_r + 0.02, 0.0])
        return pot.evaluate(Q, goal, np.array([[*c, *c, 0.02]]))

    # just inside and outside rho1: the potential and its gradient both go to zero
    inside, outside = at(P.rho1 - 1e-6), at(P.rho1 + 1e-6)
    assert outside.u == 0.0 and np.all(outside.g == 0.0)
    assert abs(inside.u) < 1e-9 and np.abs(inside.g).max() < 1e-4
    # inside the forbidden zone and even overlapping: finite, and pushing harder the deeper it is
    deep, deeper = at(0.5 * P.rho0), at(-0.01)
    assert np.isfinite(deep.u) and np.isfinite(deeper.u) and np.all(np.isfinite(deeper.g))
    assert np.linalg.norm(deeper.g) > np.linalg.norm(deep.g) > 0
    assert deeper.d_min < 0 < deep.d_min


def test_capsules_on_links_0_and_1_ignore_planes():
    pot = SpatialPotential(MODEL, SpatialParams(k_att=0.0, k_lim=0.0))
    q = np.zeros(MODEL.n)  # upright: only the base stands on the table
    ev = pot.evaluate(q, np.zeros(3), np.zeros((0, 7)), PLANES)
    assert ev.u == 0.0 and ev.active_pairs == 0


def test_bad_inputs_raise_typed_errors():
    pot = SpatialPotential(MODEL)
    with pytest.raises(InputShapeError):
        pot.evaluate(Q[:6], _goal(), OBSTACLES)
    with pytest.raises(InputShapeError):
        pot.evaluate(Q, _goal(), OBSTACLES[:, :6])
    with pytest.raises(NonFiniteError):
        pot.evaluate(Q, _goal() * np.nan, OBSTACLES)
    with pytest.raises(InputValueError, match=r"capsule radii \(column 6\) must be >= 0"):
        pot.evaluate(Q, _goal(), OBSTACLES * np.array([1, 1, 1, 1, 1, 1, -1.0]))
    with pytest.raises(InputValueError, match="unit vectors"):
        pot.evaluate(Q, _goal(), OBSTACLES, np.array([[0.0, 0.0, 2.0, 0.0]]))  # not a unit normal
    with pytest.raises(ConfigurationError, match="rho0 < rho1"):
        SpatialParams(rho0=0.3, rho1=0.2)
    with pytest.raises(ConfigurationError, match="eps and lambda_max must be > 0"):
        SpatialParams(lambda_max=0.0)
    with pytest.raises(ConfigurationError, match="k_rep must be a number"):
        SpatialParams(k_rep="1")
