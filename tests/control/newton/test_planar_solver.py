import numpy as np
import pytest

from safecobot.control.newton import PlanarPotential, PotentialParams, largest_safe_step, planar_world, run
from safecobot.errors import InputValueError


def test_world_is_deterministic_and_valid():
    a, b = planar_world(5), planar_world(5)
    np.testing.assert_array_equal(a.obstacles, b.obstacles)
    np.testing.assert_array_equal(a.goal, b.goal)
    assert a.n == 15 and a.m == 10
    assert not np.array_equal(a.obstacles, planar_world(6).obstacles)
    np.testing.assert_allclose(a.points(a.q0)[-1], [0.0, 1.5], atol=1e-12)  # vertically straight
    assert PlanarPotential(a).clearance(a.q0) > 0.05


def test_cluttered_start_places_circles_beside_the_start_arm():
    base = planar_world(4)
    w = planar_world(4, start_obstacles=2)
    assert w.m == 10 and np.array_equal(base.q0, w.q0) and np.array_equal(base.goal, w.goal)
    P = w.points(w.q0)  # the straight arm along +y at x = 0
    assert np.allclose(P[:, 0], 0.0, atol=1e-12)
    for cx, cy, r in w.obstacles[:2]:
        gap = abs(cx) - r - w.link_radius  # surface distance to the straight arm
        assert 0.025 <= gap <= 0.05 and 0.2 <= cy <= 1.3
    for cx, cy, r in w.obstacles[2:]:  # the others keep 10 cm from the start arm, as in "open"
        nearest_y = min(max(cy, 0.0), P[-1, 1])
        assert np.hypot(cx, cy - nearest_y) - r >= 0.10
    with pytest.raises(InputValueError, match="start_obstacles <= n_obstacles"):
        planar_world(4, start_obstacles=11)


def test_newton_reaches_goal_and_run_records():
    w = planar_world(3)
    r = run(w, "newton", 0.2, max_iter=500, record=True)
    assert r.status == "reached" and r.final_error < 0.02
    assert r.Q.shape == (r.iterations + 1, 15) and r.D.shape == (r.iterations + 1, 10)
    assert r.min_clearance > 0 and np.all(r.C > 0)
    np.testing.assert_allclose(r.Q[0], w.q0)


def test_unsafe_step_is_detected_and_search_finds_safe_step():
    w = planar_world(3)
    big = run(w, "gd", 5.0, max_iter=200)
    assert big.status in ("unsafe", "non-finite")
    a, res, _runs = largest_safe_step(w, "gd", alpha0=1e-3, max_iter=3000)
    assert a > 0 and res.status in ("reached", "capped") and res.min_clearance > 0
    assert run(w, "gd", a, max_iter=3000).status == res.status
    with pytest.raises(InputValueError, match="unknown method 'bogus'; choose one of newton, gd"):
        run(w, "bogus", 0.1)
    with pytest.raises(InputValueError, match="alpha > 0"):
        run(w, "gd", -0.1)


def test_motion_check_catches_passing_through():
    """A step that jumps a link across a circle is unsafe even if both ends are clear."""
    w0 = planar_world(0)
    from safecobot.control.newton import PlanarWorld

    w = PlanarWorld(15, 0.1, 0.005, np.array([[-0.3, 1.2, 0.03]]), np.array([-0.6, 1.2]), w0.q0)
    params = PotentialParams(k_rep=0.0, rho1=0.06)
    # no repulsion: one huge normalised gradient step sweeps the arm over the circle
    r = run(w, "gd_unit", 1.2, params, max_iter=1)
    assert r.status == "unsafe"


def test_search_prefers_a_step_that_reaches_over_one_stuck_in_a_local_minimum():
    """Open scene, seed 7: momentum steps near 0.0115 are safe but settle 40 cm short of the goal
    (a local minimum); the largest safe step would be one of them. The search returns the largest
    step whose run arrives."""
    w = planar_world(7)
    tried = []
    a, res, runs = largest_safe_step(w, "momentum", alpha0=1e-3, max_iter=20000, tried=tried)
    assert runs == len(tried) and res.status == "reached" and res.final_error < 0.02
    stuck = [b for b, r in tried if r.status == "capped" and r.final_error > 0.3]
    assert stuck and max(stuck) > a  # a larger safe step existed, and never arrived
    assert a == max(b for b, r in tried if r.status == "reached")
    assert run(w, "momentum", a, max_iter=20000).iterations == res.iterations


def test_search_falls_back_to_the_largest_safe_step_when_no_run_arrives():
    w = planar_world(3)
    a, res, _runs = largest_safe_step(w, "gd", alpha0=1e-3, max_iter=5)
    assert res.status == "capped" and a > 0
    assert all(run(w, "gd", b, max_iter=5).status == "capped" for b in (a / 2, a))


def test_gradient_count_follows_the_attraction_gain_newton_does_not():
    """Cluttered start, seed 8: a 10x stiffer attraction (damping scaled with it) leaves Newton's
    iterations alone (6 and 6 when recorded) and cuts the gradient's about 10x (5486 -> 579): its
    fixed step is held by the repulsion near the start, its rate near the goal is alpha k_att sigma^2."""
    w = planar_world(8, start_obstacles=2)
    counts = {}
    for k_att in (0.1, 1.0):
        p = PotentialParams(k_att=k_att, eps=0.1 * k_att, lambda_max=0.1 * k_att)
        counts[k_att] = {
            m: largest_safe_step(w, m, p, alpha0=a0, max_iter=cap)[1]
            for m, a0, cap in (("newton", 0.05, 500), ("gd", 1e-4, 20000))
        }
        assert all(r.status == "reached" for r in counts[k_att].values())
    n_soft, n_stiff = counts[0.1]["newton"].iterations, counts[1.0]["newton"].iterations
    g_soft, g_stiff = counts[0.1]["gd"].iterations, counts[1.0]["gd"].iterations
    assert abs(n_soft - n_stiff) <= 2
    assert 5.0 < g_soft / g_stiff < 20.0
