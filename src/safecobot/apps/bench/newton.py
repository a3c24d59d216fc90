"""``safecobot bench newton``: the Newton-method planar test (thesis sec. 3.4.3) over several seeds.

For each seed: the full ``newton-planar`` scenario (Tests 1 and 2, each method with its largest
safe step found by search, figures as Figs. 3.23-3.28 in ``out/seed<N>/report.html``). Then, for
the suite: iterations per method and seed, the ratios against the targets, and the time
of one Newton iteration (15 DoF, 10 circles) from Python against the same iteration in plain
numpy. Writes ``out/metrics.json``, ``out/report.html`` and its section of docs/benchmarks.md.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console
from rich.table import Table

from ...control.newton import PlanarPotential, PotentialParams, planar_world
from ..report import write_report
from ..scenarios import newton_planar
from ._report import machine_description, markdown_table, write_section

COMMAND = "safecobot bench newton"
SEEDS_FULL = tuple(range(10))
SEEDS_QUICK = (1, 3)
#: The gains the planar test was first recorded with: an attraction 10x stiffer against the same
#: repulsion, the damping scaled with it (docs/newton.md, "Gains"). Run beside the defaults to show
#: which method's iteration count depends on them.
STIFF_ATTRACTION = PotentialParams(k_att=1.0, eps=0.1, lambda_max=0.1)


def numpy_iteration_us(seed: int = 0, repeats: int = 5, calls: int = 50) -> float:
    """The same iteration composed in Python: the compiled evaluation, then numpy eigh and solve."""
    w = planar_world(seed)
    p = PotentialParams()
    pot = PlanarPotential(w, p)
    q = newton_planar.run_method(w, "newton", 0.1, p, max_iter=5, record=True).Q[-1].copy()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            ev = pot.evaluate(q)
            wv, V = np.linalg.eigh(ev.H)
            smin = np.abs(wv).min()
            lam = p.lambda_max * (1 - (smin / p.eps) ** 2) if smin < p.eps else 0.0
            q - 0.1 * (V @ ((V.T @ ev.g) / (np.abs(wv) + lam)))
        best = min(best, (time.perf_counter() - t) / calls)
    return best * 1e6


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    t0 = time.perf_counter()
    out = Path(out) / "newton"
    seeds = SEEDS_QUICK if quick else SEEDS_FULL
    scenes = {}
    for scene in newton_planar.SCENES:
        per_seed = [newton_planar.run(out / scene / f"seed{s}", seed=s, console=console, scene=scene) for s in seeds]
        scenes[scene] = _scene_metrics(per_seed)
    sensitivity = {scene: _gain_sensitivity(seeds, k) for scene, k in newton_planar.SCENES.items()}
    us_numpy = numpy_iteration_us(seeds[0])
    us = min(m["newton_iteration_us"] for m in scenes.values())
    penetration = any(m["penetration"] for m in scenes.values())
    default = scenes[newton_planar.DEFAULT_SCENE]  # top-level keys: the scene `run newton-planar` runs
    metrics = {
        "quick": quick,
        "machine": machine_description(),
        "seeds": list(seeds),
        **{
            k: default[k]
            for k in (
                "iterations_newton",
                "iterations_gd",
                "iterations_momentum",
                "status",
                "ratio_gd_over_newton",
                "ratio_momentum_over_newton",
                "min_clearance_newton_m",
                "min_clearance_gd_m",
            )
        },
        "scenes": scenes,
        "stiff_attraction": {"k_att": STIFF_ATTRACTION.k_att, "scenes": sensitivity},
        "newton_iteration_us": us,
        "numpy_iteration_us": us_numpy,
        "penetration": penetration,
        "targets": {f"ratio_100x_every_seed_{scene}": m["ratio_100x_every_seed"] for scene, m in scenes.items()}
        | {"iteration_under_50_us": bool(us < 50.0), "no_penetration": not penetration},
        "wall_s": time.perf_counter() - t0,
    }
    rows: dict[str, list[list[str]]] = {}
    for scene, m in scenes.items():
        table = Table(title=f"{COMMAND}: scene {scene}")
        for c in ("seed", "newton", "gd", "momentum", "gd/newton", "min clear. newton", "min clear. gd"):
            table.add_column(c)
        rows[scene] = []
        for i, s in enumerate(seeds):
            row = [
                str(s),
                f"{m['iterations_newton'][i]} ({m['status'][i][0]})",
                f"{m['iterations_gd'][i]} ({m['status'][i][1]})",
                f"{m['iterations_momentum'][i]} ({m['status'][i][2]})",
                f"{m['ratio_gd_over_newton'][i]:.1f}x",
                f"{m['min_clearance_newton_m_each'][i] * 100:.1f} cm",
                f"{m['min_clearance_gd_m_each'][i] * 100:.1f} cm",
            ]
            rows[scene].append(row)
            table.add_row(*row)
        console.print(table)
    console.print(f"one Newton iteration {us:.1f} µs (numpy composition {us_numpy:.1f} µs)")
    write_section(markdown, "newton", _body(metrics, rows, _sensitivity_rows(scenes, sensitivity, seeds)))
    fig = Figure(figsize=(12, 4))
    axs = fig.subplots(1, len(scenes), sharey=True)
    x = np.arange(len(seeds))
    for ax, (scene, m) in zip(np.atleast_1d(axs), scenes.items()):
        for k, (name, key) in enumerate(
            (("Newton", "iterations_newton"), ("fixed-step GD", "iterations_gd"), ("momentum", "iterations_momentum"))
        ):
            ax.bar(x + (k - 1) * 0.27, m[key], 0.27, label=name)
        ax.set_yscale("log")
        ax.set_xticks(x, [str(s) for s in seeds])
        ax.set_xlabel("seed")
        ax.set_title(f"scene {scene}")
    np.atleast_1d(axs)[0].set_ylabel("iterations to 2 cm")
    np.atleast_1d(axs)[0].legend()
    write_report(
        out,
        "Newton-method benchmark: planar 15-DoF arm, 10 circles",
        metrics,
        [
            (
                "Test 2 iterations per seed and method (log scale), each scene; per-seed reports with "
                "Figs. 3.23-3.28 in <scene>/seed<N>/report.html.",
                fig,
            )
        ],
    )
    return metrics


def _gain_sensitivity(seeds, start_obstacles: int) -> dict:
    """Test 2 iterations per method and seed with STIFF_ATTRACTION instead of the default gains."""
    its: dict[str, list[int]] = {m: [] for m in ("newton", "gd", "momentum")}
    for s in seeds:
        t2 = newton_planar.test2(planar_world(s, start_obstacles=start_obstacles), STIFF_ATTRACTION, record=False)
        for m in its:
            its[m].append(t2[m]["run"].iterations)
    return {f"iterations_{m}": v for m, v in its.items()} | {
        "ratio_gd_over_newton": [g / max(n, 1) for g, n in zip(its["gd"], its["newton"])]
    }


def _sensitivity_rows(scenes: dict, sensitivity: dict, seeds) -> list:
    """One row per scene and seed: Newton, GD and their ratio under the default and the stiff gains."""
    rows = []
    for scene, m in scenes.items():
        st = sensitivity[scene]
        for i, s in enumerate(seeds):
            rows.append(
                [
                    scene,
                    str(s),
                    f"{m['iterations_newton'][i]} / {st['iterations_newton'][i]}",
                    f"{m['iterations_gd'][i]} / {st['iterations_gd'][i]}",
                    f"{m['ratio_gd_over_newton'][i]:.0f}x / {st['ratio_gd_over_newton'][i]:.0f}x",
                ]
            )
    return rows


def _scene_metrics(per_seed: list) -> dict:
    """The per-seed figures of one scene as lists, and its verdict on the ratio target."""
    ratios = [m["ratio_gd_over_newton"] for m in per_seed]
    return {
        "iterations_newton": [m["iterations_newton"] for m in per_seed],
        "iterations_gd": [m["iterations_gd"] for m in per_seed],
        "iterations_momentum": [m["iterations_momentum"] for m in per_seed],
        "status": [[m["status_newton"], m["status_gd"], m["status_momentum"]] for m in per_seed],
        "ratio_gd_over_newton": ratios,
        "ratio_momentum_over_newton": [m["ratio_momentum_over_newton"] for m in per_seed],
        "min_clearance_newton_m_each": [m["min_clearance_newton_m"] for m in per_seed],
        "min_clearance_gd_m_each": [m["min_clearance_gd_m"] for m in per_seed],
        "min_clearance_newton_m": min(m["min_clearance_newton_m"] for m in per_seed),
        "min_clearance_gd_m": min(m["min_clearance_gd_m"] for m in per_seed),
        "newton_iteration_us": min(m["newton_iteration_us"] for m in per_seed),
        "penetration": any(m["penetration"] for m in per_seed),
        "ratio_100x_every_seed": bool(min(ratios) >= 100.0 and all(m["status_newton"] == "reached" for m in per_seed)),
    }


def _body(m: dict, rows: dict, sensitivity_rows: list) -> str:
    t = m["targets"]
    lines = [
        "## Newton-method collision avoidance (planar test)",
        "",
        f"`{COMMAND}` on {m['machine']}; thesis sec. 3.4.3, 15-DoF planar arm, 10 circles, goal 2 cm; each method"
        " with its largest step that never passes into or through an obstacle (searched, not tuned by hand);"
        f" gradient runs capped at {newton_planar.GD_CAP} iterations. Thesis Table 3.3: Newton 55, fixed-step GD"
        " 18073, momentum 7928. Scenes (docs/newton.md): *cluttered-start* (the default), two of the ten circles"
        " stand 2.5-5 cm beside the straight start configuration; *open*, the arm starts at least 10 cm from every"
        f" circle. Gains: k_att {PotentialParams().k_att:g}, k_rep {PotentialParams().k_rep:g}.",
        "",
    ]
    for scene, r in rows.items():
        lines += [
            f"Scene *{scene}*:",
            "",
            markdown_table(
                [
                    "seed",
                    "Newton",
                    "fixed-step GD",
                    "momentum",
                    "GD / Newton",
                    "min clearance Newton",
                    "min clearance GD",
                ],
                r,
            ),
            "",
        ]
    lines += [
        f"The same Test 2 with an attraction {STIFF_ATTRACTION.k_att / PotentialParams().k_att:g}x stiffer"
        f" (k_att {STIFF_ATTRACTION.k_att:g}, damping {STIFF_ATTRACTION.lambda_max:g}), default / stiff:",
        "",
        markdown_table(["scene", "seed", "Newton", "fixed-step GD", "GD / Newton"], sensitivity_rows),
        "",
    ]
    verdict = []
    for scene, sm in m["scenes"].items():
        ok = t[f"ratio_100x_every_seed_{scene}"]
        verdict.append(
            [
                f"GD needs >= 100x the Newton iterations, every seed ({scene})",
                f"min {min(sm['ratio_gd_over_newton']):.1f}x, median {np.median(sm['ratio_gd_over_newton']):.0f}x",
                "met" if ok else "MISSED",
            ]
        )
    verdict += [
        [
            "one Newton iteration < 50 µs from Python",
            f"{m['newton_iteration_us']:.1f} µs (numpy composition {m['numpy_iteration_us']:.1f} µs)",
            "met" if t["iteration_under_50_us"] else "MISSED",
        ],
        [
            "no obstacle penetration on any seed",
            "none" if t["no_penetration"] else "PENETRATION",
            "met" if t["no_penetration"] else "MISSED",
        ],
    ]
    lines.append(markdown_table(["target", "measured", "verdict"], verdict))
    return "\n".join(lines)
