"""Newton's method on the potential field (thesis sec. 3.4): the 15-DoF planar arm among 10 circles.

Draws the planar test from a seed, evaluates the joint-space gradient (3.39) and Hessian (3.38)
of the total potential, takes one damped Newton step (3.37), then lets each method run to the
goal with its largest step that never passes through an obstacle (found by search).
Run: ``python examples/newton_planar.py`` (a few seconds).
"""

import numpy as np

from safecobot.control.newton import NewtonStepper, PlanarPotential, largest_safe_step, planar_world

# 15 links of 0.1 m, 10 circles (two of them beside the start arm: the default scene of
# `safecobot run newton-planar`), a goal; the arm starts vertically straight
world = planar_world(seed=6, start_obstacles=2)
pot = PlanarPotential(world)
ev = pot.evaluate(world.q0)
print(f"start: u = {ev.u:.3f}, |g| = {np.linalg.norm(ev.g):.3f}, H {ev.H.shape}, clearance {ev.clearance:.3f} m")

q1 = NewtonStepper(pot).step(world.q0, alpha=0.5)
print(f"one damped Newton step moves the tip {np.linalg.norm(world.points(q1)[-1] - world.points(world.q0)[-1]):.3f} m")

for method, alpha0, cap in (("newton", 0.05, 500), ("gd", 1e-4, 20000)):
    alpha, res, runs = largest_safe_step(world, method, alpha0=alpha0, max_iter=cap)
    print(
        f"{method:>6}: largest safe step {alpha:.4g} ({runs} trial runs) -> {res.iterations} iterations, "
        f"{res.status}, tip error {res.final_error * 100:.1f} cm, min clearance {res.min_clearance * 100:.1f} cm"
    )
