"""``safecobot bench control``: the cost of one collision-avoidance step (thesis sec. 3.3.5) from Python.

Target: the whole control step -- kinematics, every robot capsule against every human capsule,
the partial Jacobian at the closest point, the Jacobian at the EEF, both damped-least-squares
solves and the limits -- under 50 µs p50 from Python for the iiwa 14 (4 capsules) against 5-7
human capsules. Measured, side by side in one process:

- ``AvoidanceController.step`` (one Numba kernel on preallocated buffers, called through its
  compiled entry point, ``safecobot._kernel_call.Kernel``): per-call p50 / p99 / p99.9 from
  individually timed calls after a warm-up, and the median of interleaved rounds;
- the same step in plain numpy (``ReferenceAvoidanceController``), for scale;
- the same step composed from the public compiled building blocks called one by one from Python
  (``capsule_table`` into a ``PairwiseQuery``, two ``jacobian`` calls, two ``dls`` solves, the numpy
  limits), to show what one kernel saves.

The coworker stands inside the influence zone (repulsion, reshaping and the anti-windup gate all
active), so every branch of the step is taken.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from ... import geometry, kinematics, robots
from ...control import AvoidanceConfig, AvoidanceController, ReferenceAvoidanceController
from ...control.limits import apply_limits
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench control"
TARGET_P50_S = 50e-6
HUMAN_SIZES = (5, 6, 7)

#: A standing coworker in front of the robot, robot base frame [m]: torso+head, upper arms,
#: forearms, lower legs (start, end, radius), the first k used.
_BONES = (
    ((0.95, 0.0, -0.95), (0.95, 0.0, 0.75), 0.17),  # torso and head (robot on a 1 m table)
    ((0.92, 0.20, 0.45), (0.74, 0.20, 0.40), 0.05),  # upper arm, left
    ((0.74, 0.20, 0.40), (0.64, 0.06, 0.52), 0.045),  # forearm, left: reaching towards the tool
    ((0.90, -0.20, 0.45), (0.85, -0.25, 0.15), 0.05),  # upper arm, right
    ((0.85, -0.25, 0.15), (0.80, -0.25, -0.10), 0.045),  # forearm, right
    ((0.95, 0.10, -1.00), (0.95, 0.10, -1.45), 0.06),  # lower leg, left
    ((0.95, -0.10, -1.00), (0.95, -0.10, -1.45), 0.06),  # lower leg, right
)


def scene(k: int, seed: int = 0):
    """iiwa 14 at home, goal 2 cm off its TCP, k human capsules (k, 7) and their end-point velocities."""
    m = robots.iiwa14()
    q = robots.HOME.copy()
    goal = kinematics.tcp_pose(m, q)[:3, 3] + [0.0, 0.02, 0.0]
    H = np.array([[*s, *e, r] for s, e, r in _BONES[:k]])
    V = np.random.default_rng(seed).normal(0.0, 0.2, (k, 2, 3))
    return m, q, goal, H, V


def composed_step(m, cfg: AvoidanceConfig, query: geometry.PairwiseQuery, q, qd, goal, V):
    """The step from the public compiled pieces, called one by one (no reshaping or integral state)."""
    kinematics.capsule_table(m, q, out=query.a)
    res = query.run()
    i, j = res.index
    r1 = res.point_a
    link = m.capsules[i].link
    frames = kinematics.link_frames(m, q)
    T = frames[link - 1]
    J_cp = kinematics.jacobian(m, q, link=link, point=T[:3, :3].T @ (r1 - T[:3, 3]))[:3]
    T_e, J_e = kinematics.tcp_pose_and_jacobian(m, q)
    s = -res.normal
    v_rel = (J_cp @ qd - 0.5 * (V[j, 0] + V[j, 1])) @ s
    d0 = cfg.d1 - cfg.c_v * v_rel if v_rel < 0 else cfg.d1
    gap = res.distance - cfg.d_cr
    v_rep = 0.0 if gap >= d0 else (cfg.v_rep_max if gap <= 0 else min(cfg.k1 * (d0 / gap - 1), cfg.v_rep_max))
    beta = 2.0 / (1.0 + np.exp(-((gap / d0) ** 2))) - 1.0 if gap > 0 else 0.0
    v_att = beta * -cfg.kp * (T_e[:3, 3] - goal)
    qd_cmd = kinematics.dls(J_e[:3], cfg.damping) @ v_att + kinematics.dls(J_cp, cfg.damping) @ (v_rep * s)
    return apply_limits(qd_cmd, q, m.q_min, m.q_max, m.qd_max, cfg.limit_zone, J_e[:3], cfg.v_max)[0]


def per_call_times(fn, n: int, warmup: int) -> np.ndarray:
    """Seconds of each of n individually timed calls after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    out = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        fn()
        out[i] = clock() - t0
    return out * 1e-9


def _percentiles(t: np.ndarray) -> dict:
    p50, p99, p999 = np.percentile(t, [50, 99, 99.9])
    return {
        "p50_s": float(p50),
        "p99_s": float(p99),
        "p999_s": float(p999),
        "max_s": float(t.max()),
        "calls": int(t.size),
    }


def measure(k: int, quick: bool) -> dict:
    """Timings of the three implementations for k human capsules."""
    m, q, goal, H, V = scene(k)
    cfg = AvoidanceConfig()
    ctrl = AvoidanceController(m, cfg)
    ref = ReferenceAvoidanceController(m, cfg)
    query = geometry.PairwiseQuery(len(m.capsules), k)
    query.b[:] = H
    qd = np.zeros(m.n)
    out = np.empty(m.n)
    cmd, info = ctrl.step(q, qd, goal, H, V, out=out)
    assert info.in_safety_zone and info.v_rep > 0.0, "the benchmark scene must exercise the repulsion"
    ref_cmd, _ = ReferenceAvoidanceController(m, cfg).step(q, qd, goal, H, V)
    agree = float(np.abs(cmd - ref_cmd).max())

    def fast():
        ctrl.step(q, qd, goal, H, V, out=out)

    def fast_alloc():
        ctrl.step(q, qd, goal, H, V)

    def numpy_ref():
        ref.step(q, qd, goal, H, V)

    def composed():
        composed_step(m, cfg, query, q, qd, goal, V)

    n_fast = 20000 if quick else 200000
    n_slow = 200 if quick else 2000
    fast_t = per_call_times(fast, n_fast, warmup=n_fast // 10)
    ref_t = per_call_times(numpy_ref, n_slow, warmup=20)
    comp_t = per_call_times(composed, n_slow * 5, warmup=100)
    med = compare(
        {
            "kernel step (out=)": fast,
            "kernel step (allocating)": fast_alloc,
            "composed": composed,
            "numpy reference": numpy_ref,
        },
        rounds=5 if quick else 15,
        target_s=2e-3 if quick else 1e-2,
    )
    return {
        "k": k,
        "step": _percentiles(fast_t),
        "numpy_reference": _percentiles(ref_t),
        "composed": _percentiles(comp_t),
        "median_s": med,
        "max_abs_diff_vs_reference": agree,
        "ratio_p50_to_target": float(np.percentile(fast_t, 50) / TARGET_P50_S),
    }


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    t0 = time.perf_counter()
    rows = [measure(k, quick) for k in HUMAN_SIZES]
    wall = time.perf_counter() - t0
    table = Table(title="One avoidance step from Python, iiwa 14 (4 capsules)")
    for col in ("human capsules", "step p50", "step p99", "p50 / 50 µs", "numpy reference p50", "composed p50"):
        table.add_column(col)
    for r in rows:
        table.add_row(
            str(r["k"]),
            fmt_time(r["step"]["p50_s"]),
            fmt_time(r["step"]["p99_s"]),
            f"{r['ratio_p50_to_target']:.3f}",
            fmt_time(r["numpy_reference"]["p50_s"]),
            fmt_time(r["composed"]["p50_s"]),
        )
    console.print(table)
    worst = max(r["step"]["p50_s"] for r in rows)
    met = worst < TARGET_P50_S
    console.print(f"worst p50 {fmt_time(worst)} (target < {fmt_time(TARGET_P50_S)}: {'met' if met else 'MISSED'})")
    body = markdown_body(rows, quick, wall)
    write_section(markdown, "control", body)
    return {
        "quick": quick,
        "machine": machine_description(),
        "wall_s": wall,
        "rows": rows,
        "target_p50_s": TARGET_P50_S,
        "target_met": met,
    }


def markdown_body(rows: list[dict], quick: bool, wall: float) -> str:
    worst = max(r["step"]["p50_s"] for r in rows)
    met = worst < TARGET_P50_S
    per_call = [
        [
            str(r["k"]),
            fmt_time(r["step"]["p50_s"]),
            fmt_time(r["step"]["p99_s"]),
            fmt_time(r["step"]["p999_s"]),
            f"{r['ratio_p50_to_target']:.3f}",
            fmt_time(r["numpy_reference"]["p50_s"]),
            fmt_time(r["numpy_reference"]["p99_s"]),
            f"{r['numpy_reference']['p50_s'] / r['step']['p50_s']:.0f}x",
            fmt_time(r["composed"]["p50_s"]),
            f"{r['composed']['p50_s'] / r['step']['p50_s']:.1f}x",
            f"{r['max_abs_diff_vs_reference']:.1e}",
        ]
        for r in rows
    ]
    medians = [[str(r["k"])] + [fmt_time(v) for v in r["median_s"].values()] for r in rows]
    return "\n".join(
        [
            "## Control (collision-avoidance step)",
            "",
            f"Command: `{COMMAND}{' --quick' if quick else ''}`. Machine: {machine_description()}. Total run time"
            f" {wall:.0f} s.",
            "",
            "One `AvoidanceController.step` (thesis sec. 3.3.5) for the iiwa 14 (4 body capsules) against k human"
            " capsules, called from Python with `out=`: forward kinematics, all 4 x k capsule distances, the partial"
            " Jacobian at the closest point, the EEF Jacobian, both damped-least-squares solves (eqs. 3.33-3.35),"
            " repulsion with reshaping, attraction with the anti-windup integral, joint position / velocity limits and"
            " the EEF cap. The coworker stands inside the influence zone, so every term is live. Per-call percentiles"
            f" come from {rows[0]['step']['calls']} individually timed calls after a warm-up (the timer adds about"
            " 0.1 µs). *numpy reference*: `ReferenceAvoidanceController`, the same step in plain numpy (same result,"
            " last column)."
            " *composed*: the same step from the public compiled pieces called one by one from Python"
            " (`capsule_table` into a `PairwiseQuery`, `link_frames`, `jacobian`, `tcp_pose_and_jacobian`, two `dls`,"
            " `apply_limits`).",
            "",
            markdown_table(
                [
                    "human capsules",
                    "step p50",
                    "step p99",
                    "step p99.9",
                    "p50 / 50 µs",
                    "numpy ref p50",
                    "numpy ref p99",
                    "numpy ref / step",
                    "composed p50",
                    "composed / step",
                    "max |step - numpy ref| [rad/s]",
                ],
                per_call,
            ),
            "",
            "Medians of interleaved rounds (per call):",
            "",
            markdown_table(["human capsules"] + list(rows[0]["median_s"]), medians),
            "",
            markdown_table(
                ["target", "measured", "verdict"],
                [
                    [
                        f"whole step < {TARGET_P50_S * 1e6:.0f} µs p50 from Python, iiwa 14 vs 5-7 human capsules",
                        f"worst p50 {fmt_time(worst)} ({worst / TARGET_P50_S:.3f} of the budget)",
                        "met" if met else "**MISSED**",
                    ]
                ],
            ),
        ]
    )
