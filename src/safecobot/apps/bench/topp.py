"""``safecobot bench topp``: time-optimal path parametrisation (thesis sec. 5.2.5) vs toppra.

For each problem (same path, same grid, same limits, same dynamics) both planners run in this
process:

- ours: :func:`safecobot.planning.time_optimal` (path-projected dynamics from GDAHJ + recursive
  Christoffel symbols, eqs. 5.37/5.50; reachability kernel in Numba);
- toppra: ``SplineInterpolator`` on the same waypoints (the same scipy cubic spline),
  ``JointVelocityConstraint``, ``JointAccelerationConstraint`` and ``JointTorqueConstraint`` (its
  generic interface, called with ``safecobot.dynamics.inverse_dynamics`` of the loaded model), all
  with the Collocation discretisation (toppra's acceleration constraint defaults to Interpolation;
  ours is collocated), ``TOPPRA(..., solver_wrapper="seidel")``.

Figures: the durations (both summed as ``2 ds / (sd_i + sd_i+1)``, the constant-acceleration
parametrisation of the grid solution), their relative difference, and the re-plan time with a new
payload (the path samples are kept; the model, the projected dynamics / constraint coefficients and
the reachability passes are redone), timed in interleaved rounds after a warm-up.
Targets: durations within 1 %, re-plan of a 7-DoF path of 100 grid points < 20 ms.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from ... import dynamics, planning, robots
from ..report import write_report
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench topp"
GRID = 100
DURATION_MAX_REL = 0.01
REPLAN_MAX_S = 20e-3
DOWN = np.diag([1.0, -1.0, -1.0])


def _pose(p) -> np.ndarray:
    """TCP pointing down, x axis radial from the base axis."""
    a = np.arctan2(p[1], p[0])
    T = np.eye(4)
    T[:3, :3] = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]) @ DOWN
    T[:3, 3] = p
    return T


def problems() -> list[dict]:
    """The benchmark problems: name, base model, payload, path, limits factors."""
    m14, m7 = robots.iiwa14(), robots.iiwa7()
    home = robots.HOME
    joint = planning.JointPath(
        np.deg2rad([[0, 20, 0, -70, 0, 90, 0], [40, 40, 20, -60, 30, 60, 40], [90, 10, -10, -90, -20, 80, 90]])
    )
    from ...kinematics import inverse

    qa = inverse(m14, _pose([0.55, -0.35, 0.35]), home, restarts=5, nullspace_gain=0.5, q_nominal=home).q
    line = planning.line_path(m14, _pose([0.55, -0.35, 0.35]), _pose([0.5, 0.25, 0.55]), qa, samples=31)
    qb = inverse(m14, _pose([0.6, 0.0, 0.4]), home, restarts=5, nullspace_gain=0.5, q_nominal=home).q
    arc = planning.arc_path(m14, _pose([0.6, 0.0, 0.4]), [0.0, 0.0, 0.4], [0.0, 0.0, 1.0], 1.2, qb, samples=41)
    joint7 = planning.JointPath(
        np.deg2rad([[-60, 30, 0, -80, 0, 70, 0], [0, 50, 10, -50, 20, 60, 30], [70, 25, -20, -95, -10, 75, 60]])
    )
    payload = (8.0, [0.0, 0.0, 0.08], np.diag([0.04, 0.04, 0.03]))
    return [
        {"name": "iiwa14 joint spline, 8 kg", "model": m14, "payload": payload, "path": joint, "qdd": 20.0, "tf": 0.45},
        {
            "name": "iiwa14 Cartesian line, 8 kg",
            "model": m14,
            "payload": payload,
            "path": line,
            "qdd": 20.0,
            "tf": 0.45,
        },
        {"name": "iiwa14 Cartesian arc, 8 kg", "model": m14, "payload": payload, "path": arc, "qdd": 20.0, "tf": 0.45},
        {
            "name": "iiwa7 joint spline, 6 kg",
            "model": m7,
            "payload": (6.0, [0.02, 0.0, 0.1], np.diag([0.03, 0.03, 0.02])),
            "path": joint7,
            "qdd": 20.0,
            "tf": 0.8,
        },
    ]


def _toppra_plan(ta, model, path: planning.JointPath, lim: planning.Limits, grid: np.ndarray):
    """toppra on the same problem; returns (duration, sd)."""
    import toppra.algorithm as algo
    import toppra.constraint as tc

    tau_max = lim.tau_max
    if tau_max is None:
        raise ValueError("the toppra baseline plans with torque limits; the problem has none")
    tpath = ta.SplineInterpolator(path.s_knots, path.waypoints, bc_type=path.bc_type)
    coll = tc.DiscretizationType.Collocation

    def inv_dyn(q, qd, qdd):
        return dynamics.inverse_dynamics(model, q, qd, qdd)

    cons = [
        tc.JointVelocityConstraint(np.c_[-lim.qd_max, lim.qd_max]),
        tc.JointAccelerationConstraint(np.c_[-lim.qdd_max, lim.qdd_max], discretization_scheme=coll),
        tc.JointTorqueConstraint(inv_dyn, np.c_[-tau_max, tau_max], np.zeros(model.n), discretization_scheme=coll),
    ]
    inst = algo.TOPPRA(cons, tpath, gridpoints=grid, solver_wrapper="seidel")
    _, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
    if sd is None:
        return float("nan"), None
    ds = np.diff(grid)
    return float(np.sum(2.0 * ds / (sd[:-1] + sd[1:]))), sd


def _verdict(met: bool) -> str:
    return "PASS" if met else "FAIL"


def run(quick: bool, markdown: Path, out: Path) -> dict:
    import toppra as ta

    ta.setup_logging("WARNING")
    console = Console()
    t_start = time.perf_counter()
    rounds = 5 if quick else 15
    rows, results = [], []
    for prob in problems():
        base, (pm, pc, pi) = prob["model"], prob["payload"]
        loaded = base.with_payload(pm, pc, pi)
        lim = planning.Limits.for_model(loaded, prob["qdd"], torque_fraction=prob["tf"])
        grid = planning.sample_path(prob["path"], GRID)
        ours = planning.time_optimal(loaded, grid, lim)
        d_tp, sd_tp = _toppra_plan(ta, loaded, prob["path"], lim, grid.s)
        rel = (ours.duration - d_tp) / d_tp
        sd_err = float(np.abs(ours.sd - sd_tp).max()) if sd_tp is not None else float("nan")
        # re-plan with a new payload: model merge + projected dynamics + reachability (path samples kept)
        masses = iter(np.linspace(1.0, 1.0 + pm, 10_000_000 if not quick else 1_000_000))

        # the closures run within this iteration only; the defaults bind this problem's values explicitly
        def ours_replan(base=base, masses=masses, pc=pc, pi=pi, grid=grid, lim=lim):
            m = base.with_payload(next(masses), pc, pi)
            return planning.time_optimal(m, grid, lim)

        def toppra_replan(base=base, masses=masses, pc=pc, pi=pi, grid=grid, lim=lim, path=prob["path"]):
            m = base.with_payload(next(masses), pc, pi)
            return _toppra_plan(ta, m, path, lim, grid.s)

        def ours_full(base=base, masses=masses, pc=pc, pi=pi, lim=lim, path=prob["path"]):
            m = base.with_payload(next(masses), pc, pi)
            return planning.time_optimal(m, path, lim, points=GRID)

        def ours_same_model(loaded=loaded, grid=grid, lim=lim):
            return planning.time_optimal(loaded, grid, lim)

        times = compare(
            {"ours": ours_replan, "ours_full": ours_full, "ours_model_kept": ours_same_model, "toppra": toppra_replan},
            rounds=rounds,
            target_s=2e-2 if quick else 5e-2,
            warmup=2,
        )
        kinds: dict[str, int] = {}
        for name in ours.active_names():
            key = name.split()[0]
            kinds[key] = kinds.get(key, 0) + 1
        res = {
            "problem": prob["name"],
            "dof": base.n,
            "grid": GRID,
            "duration_ours_s": ours.duration,
            "duration_toppra_s": d_tp,
            "duration_rel_diff": rel,
            "sd_max_abs_diff": sd_err,
            "replan_ours_s": times["ours"],
            "plan_from_path_ours_s": times["ours_full"],
            "replan_toppra_s": times["toppra"],
            "plan_model_kept_ours_s": times["ours_model_kept"],
            "speedup": times["toppra"] / times["ours"],
            "active_intervals": kinds,
        }
        results.append(res)
        rows.append(
            [
                prob["name"],
                f"{ours.duration:.4f} s",
                f"{d_tp:.4f} s",
                f"{100 * rel:+.1e} %",
                fmt_time(times["ours"]),
                fmt_time(times["ours_model_kept"]),
                fmt_time(times["ours_full"]),
                fmt_time(times["toppra"]),
                f"{res['speedup']:.0f}x",
                ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())),
            ]
        )
    worst_rel = max(abs(r["duration_rel_diff"]) for r in results)
    worst_replan = max(r["replan_ours_s"] for r in results if r["dof"] == 7)
    from importlib.metadata import version

    metrics = {
        "quick": quick,
        "machine": machine_description(),
        "toppra": version("toppra"),
        "results": results,
        "targets": {
            "durations_within_1pct": bool(worst_rel <= DURATION_MAX_REL),
            "replan_7dof_100pts_under_20ms": bool(worst_replan < REPLAN_MAX_S),
        },
        "worst_duration_rel_diff": worst_rel,
        "worst_replan_s": worst_replan,
        "wall_s": time.perf_counter() - t_start,
    }
    header = [
        "problem",
        "duration ours",
        "duration toppra",
        "difference",
        "re-plan ours",
        "ours, model kept",
        "plan from path ours",
        "re-plan toppra",
        "toppra / ours",
        "active limits (intervals)",
    ]
    table = Table(title=COMMAND)
    for c in header:
        table.add_column(c)
    for r in rows:
        table.add_row(*r)
    console.print(table)
    for k, v in metrics["targets"].items():
        console.print(f"{k}: {'PASS' if v else 'FAIL'}")
    body = "\n".join(
        [
            "## Time-optimal path parametrisation (TOPP-RA with payload) vs toppra",
            "",
            f"`{COMMAND}{' --quick' if quick else ''}` on {metrics['machine']}; toppra {metrics['toppra']}.",
            "",
            f"Same path (scipy cubic spline through the same waypoints), same {GRID}-point grid, same limits, same "
            "dynamics (toppra's `JointTorqueConstraint` calls `safecobot.dynamics.inverse_dynamics` of the loaded "
            "model), Collocation discretisation for every constraint, toppra's seidel LP solver. Durations are "
            "`sum 2 ds / (sd_i + sd_i+1)` for both. *Re-plan*: a new payload on a kept path sampling: "
            "`with_payload` + path-projected dynamics (ours: GDAHJ + Christoffel, eq. 5.50; toppra: 3 inverse-dynamics "
            "calls per grid point) + both reachability passes. *Ours, model kept*: the same without `with_payload` "
            "(the cost of the loaded `RobotModel`, whose last link alone is checked and repacked, is the difference). "
            "*Plan from path*: ours with a new payload, sampling the spline included.",
            "",
            markdown_table(header, rows),
            "",
            f"Targets: durations within 1 % of toppra: **{_verdict(metrics['targets']['durations_within_1pct'])}** "
            f"(worst {100 * worst_rel:.2g} %); re-plan of a 7-DoF, {GRID}-point path with a new payload under 20 ms: "
            f"**{_verdict(metrics['targets']['replan_7dof_100pts_under_20ms'])}** (worst {fmt_time(worst_replan)}).",
        ]
    )
    write_section(markdown, "topp", body)
    write_report(Path(out) / "topp", "TOPP-RA with payload vs toppra", metrics, [])
    return metrics
