"""``safecobot run newton-planar``: thesis sec. 3.4.3, the 15-DoF planar arm among 10 circles.

- Test 1 (Figs. 3.24-3.27, Table 3.2): Newton (3.43) against gradient (3.44), both with the
  normalised direction and the same step alpha, until the tip is within 2 cm (at most 300 iterations): the path of
  joint 1 (its direction reversals count the zig-zag) and the smallest distance rho - rho0 of the
  last link to the circles.
- Test 2 (Fig. 3.28, Table 3.3): iterations until the tip is within 2 cm of the goal for damped
  Newton (3.37), fixed-step gradient descent and gradient descent with momentum (beta 0.9).

Every method runs with the largest step that never passes into or through an obstacle (every
step is checked along its whole joint-space motion), found here by doubling then bisection
(:func:`safecobot.control.newton.largest_safe_step`), not tuned by hand. Gradient runs are capped
(``GD_CAP`` iterations); a capped run is reported as such.

``--scene`` (``SCENES``): ``cluttered-start`` (the default, the thesis' regime) stands two of the
ten circles 2.5-5 cm beside the straight start arm, so that the arm starts among the obstacles it
navigates through; ``open`` starts the arm at least 10 cm from every circle, where a fixed gradient
step is not held small by the repulsion and the comparison is far closer (docs/newton.md).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ...control.newton import (
    NewtonStepper,
    PlanarPotential,
    PotentialParams,
    largest_safe_step,
    planar_world,
)
from ...control.newton import run as run_method
from ...errors import ConfigurationError
from .._progress import bar
from ..report import write_report

#: What ``safecobot run newton-planar`` runs, in one line (``safecobot run --help``).
SUMMARY = "damped Newton against gradient descent, 15-DoF planar arm among 10 circles (no twin)"

#: Scenes of the planar test: circles placed beside the straight start configuration (see
#: :func:`safecobot.control.newton.planar_world`): "cluttered-start" starts with two of the ten
#: 2.5-5 cm from the arm, "open" starts clear of them.
SCENES = {"cluttered-start": 2, "open": 0}
DEFAULT_SCENE = "cluttered-start"
NEWTON_CAP = 2000
#: The slowest recorded gradient run needs 178,022 iterations (cluttered start, seed 3).
GD_CAP = 250000
TEST1_ITERATIONS = 300
TOL = 0.02


def newton_iteration_us(world, params: PotentialParams, repeats: int = 7, calls: int = 300) -> float:
    """Best-of-``repeats`` mean time of one NewtonStepper.step from Python [µs]."""
    st = NewtonStepper(PlanarPotential(world, params))
    q = run_method(world, "newton", 0.1, params, max_iter=5, record=True).Q[-1].copy()
    out = np.empty(world.n)
    st.step(q, 0.1, out=out)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            st.step(q, 0.1, out=out)
        best = min(best, (time.perf_counter() - t) / calls)
    return best * 1e6


def test2(
    world,
    params: PotentialParams,
    gd_cap: int = GD_CAP,
    record: bool = True,
    on_method: Callable[[str], None] | None = None,
) -> dict:
    """Largest safe step and the run with it for each of newton, gd, momentum (run again with its
    joint path recorded, for the figures, if ``record``); ``on_method(name)`` is called before each."""
    res = {}
    for method, a0, cap in (("newton", 0.05, NEWTON_CAP), ("gd", 1e-4, gd_cap), ("momentum", 1e-5, gd_cap)):
        if on_method is not None:
            on_method(method)
        alpha, r, runs = largest_safe_step(world, method, params, alpha0=a0, alpha_max=1.0, tol=TOL, max_iter=cap)
        rec = (
            run_method(world, method, alpha, params, tol=TOL, max_iter=cap, record=True) if alpha > 0 and record else r
        )
        res[method] = dict(alpha=alpha, run=rec, search_runs=runs, cap=cap)
    return res


def test1(world, params: PotentialParams, iterations: int = TEST1_ITERATIONS) -> dict:
    """Normalised Newton and gradient directions with one common step, the largest with which both
    runs are safe and arrive (else the largest with which both are safe)."""
    alphas = {}
    for method in ("newton_unit", "gd_unit"):
        a, _, _ = largest_safe_step(world, method, params, alpha0=1e-3, alpha_max=0.2, tol=TOL, max_iter=iterations)
        alphas[method] = a
    alpha = min(alphas.values())
    # Safety is not monotone in the step: shrink the common step until both runs are safe and
    # arrive. A fixed-length step longer than the tolerance allows circles the goal for good,
    # and its reversals there say nothing about the path. Failing that, until both are safe.

    def shrunk(want) -> float | None:
        a = alpha
        for _ in range(60):
            if all(run_method(world, m, a, params, tol=TOL, max_iter=iterations).status in want for m in alphas):
                return a
            a *= 0.9
        return None

    alpha = shrunk(("reached",)) or shrunk(("reached", "capped")) or alpha
    out = {"alpha": alpha, "alpha_each": alphas}
    for method in ("newton_unit", "gd_unit"):
        r = run_method(world, method, alpha, params, tol=TOL, max_iter=iterations, record=True)
        dq1 = np.diff(r.Q[:, 0])
        nz = dq1[np.abs(dq1) > 1e-12]
        out[method] = dict(
            run=r,
            joint1_reversals=int(np.sum(np.sign(nz[1:]) != np.sign(nz[:-1]))),
            joint1_total_variation_rad=float(np.sum(np.abs(dq1))),
            min_last_link_distance_m=float(r.D.min()) if r.D.size else float("inf"),
        )
    return out


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    gd_cap: int = GD_CAP,
    scene: str = DEFAULT_SCENE,
) -> dict:
    if scene not in SCENES:
        raise ConfigurationError(f"--scene: unknown scene {scene!r}; choose one of {', '.join(SCENES)}")
    console = console or Console()
    t0 = time.perf_counter()
    params = PotentialParams()
    world = planar_world(seed, start_obstacles=SCENES[scene])
    names = {"newton": "damped Newton", "gd": "gradient descent (up to 250,000 iterations)", "momentum": "momentum"}
    done = 0  # steps finished
    with bar(console, "newton-planar", 5, "steps") as progress:

        def step(text: str) -> None:  # the next of the five steps begins
            nonlocal done
            progress.update(done)
            progress.describe(f"newton-planar: {text}")
            done += 1

        t2 = test2(world, params, gd_cap, on_method=lambda m: step(f"test 2: {names[m]}, largest safe step"))
        step("test 1: normalised Newton and gradient directions")
        t1 = test1(world, params)
        step("timing one Newton iteration")
        us = newton_iteration_us(world, params)
        progress.update(done)
    runs = [v["run"] for v in t2.values()] + [t1[m]["run"] for m in ("newton_unit", "gd_unit")]
    penetration = any(r.status in ("unsafe", "non-finite") or r.min_clearance <= 0.0 for r in runs)
    it = {m: t2[m]["run"].iterations for m in t2}
    metrics = {
        "seed": seed,
        "scene": scene,
        "iterations_newton": it["newton"],
        "iterations_gd": it["gd"],
        "iterations_momentum": it["momentum"],
        "status_newton": t2["newton"]["run"].status,
        "status_gd": t2["gd"]["run"].status,
        "status_momentum": t2["momentum"]["run"].status,
        "alpha_newton": t2["newton"]["alpha"],
        "alpha_gd": t2["gd"]["alpha"],
        "alpha_momentum": t2["momentum"]["alpha"],
        "gd_iteration_cap": gd_cap,
        "ratio_gd_over_newton": it["gd"] / max(it["newton"], 1),
        "ratio_momentum_over_newton": it["momentum"] / max(it["newton"], 1),
        "min_clearance_newton_m": t2["newton"]["run"].min_clearance,
        "min_clearance_gd_m": t2["gd"]["run"].min_clearance,
        "min_clearance_momentum_m": t2["momentum"]["run"].min_clearance,
        "newton_iteration_us": us,
        "penetration": bool(penetration),
        "test1": {
            "alpha": t1["alpha"],
            "iterations": TEST1_ITERATIONS,
            "status_newton": t1["newton_unit"]["run"].status,
            "status_gd": t1["gd_unit"]["run"].status,
            "iterations_newton": t1["newton_unit"]["run"].iterations,
            "iterations_gd": t1["gd_unit"]["run"].iterations,
            "newton_min_last_link_distance_m": t1["newton_unit"]["min_last_link_distance_m"],
            "gd_min_last_link_distance_m": t1["gd_unit"]["min_last_link_distance_m"],
            "newton_joint1_reversals": t1["newton_unit"]["joint1_reversals"],
            "gd_joint1_reversals": t1["gd_unit"]["joint1_reversals"],
            "newton_joint1_total_variation_rad": t1["newton_unit"]["joint1_total_variation_rad"],
            "gd_joint1_total_variation_rad": t1["gd_unit"]["joint1_total_variation_rad"],
        },
        "targets": {
            "gd_over_newton_min": 100.0,
            "newton_iteration_us_max": 50.0,
            "met_ratio": bool(it["gd"] >= 100 * it["newton"] and t2["newton"]["run"].status == "reached"),
            "met_time": bool(us < 50.0),
            "met_no_penetration": not penetration,
        },
        "thesis": {
            "iterations_newton": 55,
            "iterations_gd": 18073,
            "iterations_momentum": 7928,
            "min_distance_gd_m": 0.0102,
            "min_distance_newton_m": 0.0480,
        },
        "wall_s": time.perf_counter() - t0,
    }
    write_report(
        Path(out),
        f"Newton-method collision avoidance, 15-DoF planar arm (scene {scene}, seed {seed})",
        metrics,
        _figures(world, t1, t2),
        "Thesis sec. 3.4.3: Test 1 (normalised Newton vs gradient directions, same step) and Test 2 "
        "(iterations to 2 cm for damped Newton, fixed-step gradient descent and momentum), each method "
        "with the largest step that never passes into or through an obstacle, found by bisection.",
        console=console,
    )
    console.print(
        f"newton-planar {scene} seed {seed}: iterations newton {it['newton']} ({metrics['status_newton']}), "
        f"gd {it['gd']} ({metrics['status_gd']}), momentum {it['momentum']} ({metrics['status_momentum']}); "
        f"one Newton iteration {us:.1f} µs; penetration {penetration}",
        highlight=False,
    )
    return metrics


def _draw_world(ax, world):
    from matplotlib.patches import Circle

    for cx, cy, r in world.obstacles:
        ax.add_patch(Circle((cx, cy), r, color="tab:red", alpha=0.6))
    ax.add_patch(Circle(tuple(world.goal), 0.02, color="tab:green"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _arm(ax, world, q, **kw):
    P = world.points(q)
    kw.setdefault("ls", "-")
    ax.plot(P[:, 0], P[:, 1], marker="o", ms=2, **kw)


def _figures(world, t1, t2) -> list:
    figs = []
    rn = t2["newton"]["run"]
    fig = Figure(figsize=(6, 6))
    ax = fig.subplots()
    _draw_world(ax, world)
    ks = np.unique(np.linspace(0, len(rn.Q) - 1, 8).astype(int))
    for i, k in enumerate(ks):
        _arm(ax, world, rn.Q[k], color=(0.1, 0.2 + 0.6 * i / len(ks), 0.9), lw=1)
    ax.set_title("Newton: sequence of configurations (cf. Fig. 3.23)")
    figs.append(("Fig. 3.23: configurations of the damped Newton run (Test 2).", fig))
    n1, g1 = t1["newton_unit"]["run"], t1["gd_unit"]["run"]
    fig = Figure(figsize=(6, 6))
    ax = fig.subplots()
    _draw_world(ax, world)
    _arm(ax, world, world.q0, color="k", ls="--", lw=1)
    _arm(ax, world, n1.Q[-1], color="tab:blue", label="Newton")
    _arm(ax, world, g1.Q[-1], color="tab:red", label="gradient")
    ax.legend()
    figs.append(
        (
            f"Fig. 3.24: Test 1, configurations after {len(n1.Q) - 1} iterations of step {t1['alpha']:.4g} "
            "(start dashed).",
            fig,
        )
    )
    for title, fn in (
        ("Fig. 3.25: Test 1, joint angles [rad]", lambda r: r.Q),
        ("Fig. 3.26: Test 1, first joint angle [rad]", lambda r: r.Q[:, 0]),
        ("Fig. 3.27: Test 1, distance rho - rho0 of the last link to each circle [m]", lambda r: r.D),
    ):
        fig = Figure(figsize=(10, 3.5))
        axs = fig.subplots(1, 2, sharey=True)
        for ax, r, name in zip(axs, (n1, g1), ("Newton", "gradient")):
            ax.plot(fn(r), lw=1)
            ax.set_title(name)
            ax.set_xlabel("iteration")
        figs.append((title + ", Newton (left), gradient (right).", fig))
    fig = Figure(figsize=(14, 4.5), layout="constrained")
    axs = fig.subplots(1, 4)
    for ax, m in zip(axs[:3], ("newton", "gd", "momentum")):
        r = t2[m]["run"]
        _draw_world(ax, world)
        _arm(ax, world, r.Q[-1], color="tab:blue")
        ax.set_title(f"{m}: {r.iterations} it. ({r.status})")
    for m in ("newton", "gd", "momentum"):
        r = t2[m]["run"]
        err = np.array([np.linalg.norm(world.points(q)[-1] - world.goal) for q in r.Q[:: max(1, len(r.Q) // 2000)]])
        axs[3].semilogx(np.arange(len(err)) * max(1, len(r.Q) // 2000) + 1, err, label=m)
    axs[3].axhline(TOL, color="k", ls=":")
    axs[3].set_xlabel("iteration")
    axs[3].set_ylabel("tip error [m]")
    axs[3].legend()
    figs.append(("Fig. 3.28: Test 2, final configurations and tip error per iteration for the three methods.", fig))
    return figs
