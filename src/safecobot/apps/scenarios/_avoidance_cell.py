"""The avoidance scenarios (thesis tests 1-3, the Newton cell) on the twin: run a cell, write its report.

The loop itself -- perception, the task state machine (Alg. 3.4), the controller, staleness,
limits -- is :mod:`safecobot.cell`; this module adds what a scenario shows: the report with its
figures (distance, speed and path over time, snapshots of the twin) and the console summary.
The controller never sees the ground truth; the metrics do.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ...cell import CellSpec
from ...cell.build import cell_columns, cell_metrics, open_cell
from .._progress import bar, phase, warm_up_text
from ..report import write_report
from ._snapshots import renderer_or_none

CALIBRATION = 1.0  # s standing at the marked spot: IMU calibration, then the robot may move


def run_cell(spec: CellSpec, out: Path, seed: int, console: Console | None = None, observer=None) -> dict:
    """Run the cell ``spec`` (the twin, or real devices) for its duration, write metrics.json,
    report.html and the per-cycle record cycles.npz (:class:`~safecobot.cell.record.CycleRecord`)
    into ``out``. A real cell has no ground truth: its report shows what the loop measured.

    ``observer(obs)``, if given, is called at every logging tick (100 Hz) with a dict of plain arrays
    (robot base frame): ``t``, ``q``, ``human`` (k, 7) true coworker capsules, ``segment`` (2, 3)
    true minimum-distance points (robot, coworker), ``d_true`` [m], ``d0`` [m] (influence zone, nan
    before perception is ready), ``goal`` (3,), ``speed`` [m/s] and ``nominal`` (p, 3) path vertices
    (the live web viewer uses it).
    """
    console = console or Console()
    observers = () if observer is None else (_Observation(spec, observer),)
    with phase(console, f"{spec.name}: building the cell and learning the laser background", compiles=True):
        cell = open_cell(spec, seed, observers=observers)
    with cell, bar(console, f"{spec.name}: {warm_up_text(short=True)}", spec.duration) as progress:
        warm = [True]

        def show(t: float) -> None:
            if warm[0] and cell.loop.mode == 1:
                progress.describe(spec.name)
                warm[0] = False
            progress.update(t)

        cell.loop.run(spec.duration, progress=show)
    metrics = cell_metrics(cell)
    Path(out).mkdir(parents=True, exist_ok=True)
    cycles: dict[str, Any] = cell.loop.record.as_dict()
    np.savez_compressed(Path(out) / "cycles.npz", **cycles)
    frames = _snapshots(cell, console) if cell.truth is not None else []
    figures = _figures(spec, cell_columns(cell), frames) + _shield_figures(cycles, cell_columns(cell))
    write_report(Path(out), spec.title, metrics, figures, spec.summary, console=console)
    if cell.truth is not None:
        console.print(
            f"{spec.name}: min true distance {metrics['min_true_distance_m'] * 100:.1f} cm, contact "
            f"{metrics['contact']}, time below the SSM separation {metrics['ssm_violation_s']:.2f} s, task completed "
            f"{metrics['task_completed']}, control step p50 {metrics['control_step_us_p50']:.0f} µs, "
            f"{metrics['real_time_factor']:.1f}x real time",
            highlight=False,
        )
    else:
        console.print(
            f"{spec.name}: min perceived distance {metrics['min_perceived_distance_m'] * 100:.1f} cm, task completed "
            f"{metrics['task_completed']}, cycle period p50 {metrics['cycle_period_ms_p50']:.2f} ms "
            f"(p99 {metrics['cycle_period_ms_p99']:.2f} ms), deadline misses {metrics['deadline_miss_fraction']:.1%}",
            highlight=False,
        )
    return metrics


def _snapshots(cell, console: Console) -> list:
    """Pictures of the twin at the instants the ground truth kept (rendered after the run)."""
    import mujoco

    truth, twin = cell.truth, cell.world.twin
    if not truth.states:
        return []
    renderer = renderer_or_none(twin.mj, console, lookat=(0.6, 0.0, 1.2), distance=2.8, elevation=-20.0, azimuth=-100.0)
    if renderer is None:
        return []
    images = []
    try:
        d = twin.data
        for _, qpos, mpos, mquat in truth.states:
            d.qpos[:], d.mocap_pos[:], d.mocap_quat[:] = qpos, mpos, mquat
            mujoco.mj_forward(twin.mj, d)
            images.append(renderer.snapshot(d))
    finally:
        renderer.close()
    return images


class _Observation:
    """Loop observer that hands the live viewer a plain snapshot of every tick (after the truth's)."""

    def __init__(self, spec: CellSpec, observer) -> None:
        self.observer = observer
        path = spec.task.path
        self.nominal = (
            np.array([sg.start for sg in path.segments] + [path.end])
            if path is not None
            else np.asarray(spec.task.hold_point, float).reshape(1, 3)
        )
        self.truth = None

    def __call__(self, loop) -> None:
        truth = next(o for o in loop.observers if hasattr(o, "cols"))
        c = truth.cols
        self.observer(
            {
                "t": c["t"][-1],
                "q": loop.robot.joint_positions().copy(),
                "human": truth.human,
                "segment": np.array([c["r1"][-1], c["r2"][-1]]),
                "d_true": c["d_true"][-1],
                "d0": float(loop.controller.info.d0) if loop.ready else math.nan,
                "goal": np.array(c["goal"][-1], float),
                "speed": c["speed"][-1],
                "nominal": self.nominal,
            }
        )


def _shield_figures(cycles: dict, log: dict, every: int = 10) -> list:
    """For a shielded run: the shield's scale and mode over time, the perceived (shield, controller)
    and true separation against the S_p the shield declared, and the coworker capsule that limited
    (record columns, every ``every``-th cycle)."""
    from ...perception.human_capsules import CAPSULE_NAMES
    from ...safety.shield import MODES

    sm = cycles["shield_mode"]
    if not np.any(sm >= 0):
        return []
    t = cycles["t"][::every]
    fig = Figure(figsize=(11, 8), layout="constrained")
    a, b, c = fig.subplots(3, 1, sharex=True, height_ratios=(2, 2, 1))
    a.plot(t, cycles["alpha"][::every], label="alpha (scale of the command)")
    a.set(ylabel="alpha", ylim=(-0.05, 1.05), title="The shield's scale and mode")
    m = a.twinx()
    m.step(t, sm[::every], where="post", color="C3", alpha=0.6, label="mode")
    m.set(yticks=range(-1, len(MODES)), yticklabels=["(none)", *MODES], ylim=(-1.5, len(MODES) - 0.5))
    a.legend(fontsize=8, loc="upper left")
    m.legend(fontsize=8, loc="upper right")
    if "d_true" in log:
        b.plot(np.array(log["t"]), np.array(log["d_true"]), label="true separation (ground truth)")
    b.plot(t, cycles["d_perceived"][::every], "--", label="perceived, controller")
    b.plot(t, cycles["d_shield"][::every], ":", label="shield: swept robot to reachable occupancy")
    b.plot(t, cycles["s_p"][::every], color="k", label="S_p declared by the shield")
    b.set(ylabel="distance [m]", title="Separation against the protective separation distance")
    b.legend(fontsize=8)
    # rows of the perceived table: the IMU-tracked upper body first, then one per untracked person
    tracked = CAPSULE_NAMES[:5]
    limiting = np.minimum(cycles["limiting_human"][::every].astype(float), len(tracked))
    limiting[limiting < 0] = np.nan
    c.step(t, limiting, where="post")
    c.set(
        xlabel="time [s]",
        yticks=range(len(tracked) + 1),
        yticklabels=[*(n.replace("_", " ") for n in tracked), "other person"],
        title="Limiting coworker capsule (the shield's closest pair)",
    )
    c.tick_params(axis="y", labelsize=7)
    return [
        (
            "Safety shield: alpha and mode over time; perceived and true separation against the S_p it declared "
            "(S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r, terms in cycles.npz); the limiting capsule",
            fig,
        )
    ]


def _figures(spec: CellSpec, log: dict, frames: list) -> list:
    t = np.array(log["t"])
    tcp, goal = np.array(log["tcp"]), np.array(log["goal"])
    fig = Figure(figsize=(11, 7), layout="constrained")
    a, b, c = fig.subplots(3, 1, sharex=True)
    if "d_true" in log:
        a.plot(t, np.array(log["d_true"]), label="true (ground truth)")
    a.plot(t, np.array(log["d_perceived"], dtype=float), "--", label="perceived (laser + IMUs)")
    if log["d_fixture"]:
        a.plot(t, np.array(log["d_fixture"]), label="robot-fixture (true)")
    a.set(ylabel="min distance [m]", title="Human-robot minimum distance")
    a.legend(fontsize=8)
    b.plot(t, log["speed"])
    b.set(ylabel="TCP speed [m/s]")
    for i, axis in enumerate("xyz"):
        c.plot(t, tcp[:, i], label=f"TCP {axis}")
        c.plot(t, goal[:, i], ":", color=f"C{i}")
    c.set(xlabel="time [s]", ylabel="position (base) [m]")
    c.legend(fontsize=8, ncol=3)
    figs = [("Minimum distance, TCP speed and position (dotted: goal) over time, as in the thesis' figures", fig)]
    fig3 = Figure(figsize=(6, 5), layout="constrained")
    ax = fig3.add_subplot(projection="3d")
    ax.plot(*tcp.T, label="TCP")
    if spec.task.path is not None:
        pts = np.array([s.start for s in spec.task.path.segments] + [spec.task.path.end])
        ax.plot(*pts.T, "k--", label="nominal path")
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title="Path in the robot base frame")
    ax.legend(fontsize=8)
    figs.append(("TCP path against the nominal path (3-D)", fig3))
    if frames:
        fig4 = Figure(figsize=(11, 5), layout="constrained")
        axs = fig4.subplots(2, 3)
        for axi, img in zip(axs.ravel(), frames[:6]):
            axi.imshow(img)
            axi.set_axis_off()
        figs.append(("Snapshots of the twin", fig4))
    return figs


__all__ = ["CALIBRATION", "run_cell"]
