import numpy as np
import pytest
from newton_reference import total

from safecobot.control.newton import PlanarPotential, PlanarWorld, PotentialParams, planar_world
from safecobot.errors import InputShapeError, InputTypeError, NonFiniteError

NO_SELF = PotentialParams(k_self=0.0, rho1=0.12)


def _near_config(world, seed=0):
    """A configuration along the obstacle-free path with several repulsion terms active."""
    rng = np.random.default_rng(seed)
    q = world.q0.copy()
    q[1:] += rng.normal(0.0, 0.15, world.n - 1)
    return q


def _world():
    w = planar_world(3)
    # put two circles right next to the perturbed arm so that repulsion is active
    q = _near_config(w)
    o = w.points(q)
    extra = np.array([[o[5, 0] + 0.08, o[5, 1], 0.03], [o[11, 0] - 0.07, o[11, 1] + 0.01, 0.02]])
    return PlanarWorld(w.n, w.link_length, w.link_radius, extra, w.goal, w.q0), q


def test_kernel_matches_numpy_reference():
    w, q = _world()
    pot = PlanarPotential(w, NO_SELF)
    ev = pot.evaluate(q)
    u, g, H, _ = total(w, NO_SELF, q)
    assert ev.u == pytest.approx(u, rel=1e-12)
    np.testing.assert_allclose(ev.g, g, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ev.H, H, rtol=1e-10, atol=1e-10)
    assert np.count_nonzero(g) > 0 and ev.clearance < NO_SELF.rho1


def test_joint_gradient_matches_finite_differences_of_potential():
    w, q = _world()
    for params in (NO_SELF, PotentialParams(rho1=0.12, k_self=1e-4, self_rho1=0.2)):
        pot = PlanarPotential(w, params)
        ev = pot.evaluate(q)
        h = 1e-7
        gfd = np.array([(pot.evaluate(q + h * e).u - pot.evaluate(q - h * e).u) / (2 * h) for e in np.eye(w.n)])
        np.testing.assert_allclose(ev.g, gfd, rtol=1e-5, atol=1e-6 * np.abs(gfd).max())


def test_full_hessian_matches_finite_differences_of_joint_gradient():
    """(3.38) plus the curvature terms equals d g / d q with the control points held fixed."""
    w, q = _world()
    _, _, _, used = total(w, NO_SELF, q)
    _, _, Hfull, _ = total(w, NO_SELF, q, frozen=used, curvature=True, sliding=False)
    h = 1e-6
    cols = [
        (total(w, NO_SELF, q + h * e, frozen=used)[1] - total(w, NO_SELF, q - h * e, frozen=used)[1]) / (2 * h)
        for e in np.eye(w.n)
    ]
    Hfd = np.stack(cols, axis=1)
    np.testing.assert_allclose(Hfull, Hfd, rtol=1e-4, atol=1e-5 * np.abs(Hfd).max())


def test_sliding_closest_point_has_no_tangential_curvature():
    """A circle facing the inside of a link: translating the link along itself leaves rho unchanged,
    so the Hessian of u(rho(link + delta)) in delta is phi'' n n^T, the kernel's form for 0 < t < 1."""
    from safecobot.control.newton import _kernels as K

    a, b = np.array([0.0, 0.0]), np.array([0.1, 0.02])
    c, R = np.array([0.03, 0.09]), 0.04
    k, rho0, rho1 = 1e-2, 0.01, 0.08

    def u_of(delta):
        t = np.clip((c - a - delta) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        rho = np.linalg.norm(a + delta + t * (b - a) - c) - R
        return k / (rho - rho0) - k / (rho1 - rho0)

    h = 1e-5
    E = np.eye(2) * h
    Hfd = np.array(
        [
            [
                (u_of(E[i] + E[j]) - u_of(E[i] - E[j]) - u_of(-E[i] + E[j]) + u_of(-E[i] - E[j])) / (4 * h * h)
                for j in range(2)
            ]
            for i in range(2)
        ]
    )
    t = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    assert 0.0 < t < 1.0
    d = a + t * (b - a) - c
    _, _gx, _gy, hxx, hxy, hyy, _ = K._rep_cart(d[0], d[1], R, k, rho0, rho1, True)
    np.testing.assert_allclose([[hxx, hxy], [hxy, hyy]], Hfd, rtol=1e-4)
    # the fixed-point Hessian (tangential term phi'/r < 0) is what a link end gets
    _, _, _, fxx, fxy, fyy, _ = K._rep_cart(d[0], d[1], R, k, rho0, rho1, False)
    assert np.linalg.eigvalsh([[fxx, fxy], [fxy, fyy]])[0] < 0.0


def test_gauss_newton_hessian_is_exact_at_the_goal():
    """At the goal the attraction's curvature term vanishes: J^T k J equals d g / d q."""
    w = planar_world(1)
    q = _near_config(w, 4)
    params = PotentialParams(k_rep=0.0, k_lim=0.0, k_self=0.0)
    w_goal = PlanarWorld(w.n, w.link_length, w.link_radius, np.zeros((0, 3)), w.points(q)[-1], w.q0)
    pot = PlanarPotential(w_goal, params)
    h = 1e-6
    Hfd = np.stack([(pot.evaluate(q + h * e).g - pot.evaluate(q - h * e).g) / (2 * h) for e in np.eye(w.n)], 1)
    np.testing.assert_allclose(pot.evaluate(q).H, Hfd, atol=1e-7)


def test_inside_forbidden_zone_raises_and_bad_shapes():
    w = planar_world(0)
    c = w.points(w.q0)[7]
    wi = PlanarWorld(w.n, w.link_length, w.link_radius, np.array([[c[0] + 0.01, c[1], 0.02]]), w.goal, w.q0)
    with pytest.raises(NonFiniteError):
        PlanarPotential(wi).evaluate(w.q0)
    with pytest.raises(InputShapeError, match=r"q must have shape \(15,\)"):
        PlanarPotential(w).evaluate(np.zeros(3))
    with pytest.raises(NonFiniteError, match="q holds NaN"):
        PlanarPotential(w).evaluate(np.full(15, np.nan))
    with pytest.raises(InputTypeError, match="world must be a PlanarWorld"):
        PlanarPotential("world")
