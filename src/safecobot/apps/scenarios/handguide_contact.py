"""``safecobot run handguide-contact``: thesis sec. 4.2.3 (Figs. 4.24-4.31) on the twin.

The operator pushes the handle 250 mm along base +y; on the way the upper arm runs into a fixed box
(held on a fixture above the table, beside the elbow). With the null-space contact controller
(eqs. 4.25-4.31) the arm slides on the box while the EEF keeps its line; the same stroke with the
precision hand-guiding alone (blind to the box, as EEF-level hand guiding without it) and with the
joint-level baseline is run for comparison.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ...sim import Box, CellLayout
from ...sim.operator import Stroke
from .._progress import phase
from ..report import write_report
from ._handguide_cell import (
    SCENARIO_KEYS,
    Trial,
    calibrate_accelerometer,
    cell_layout,
    fig_joints,
    fig_paths,
    fig_positions,
    hand_model,
    real_time_factor,
    run_trials,
    start_configuration,
    stroke_metrics,
)

#: What ``safecobot run handguide-contact`` runs, in one line (``safecobot run --help``).
SUMMARY = "hand-guiding while the upper arm slides along a box (null-space contact navigation)"

START = (0.55, -0.20, 0.40)  # base frame [m]
Q_HINT = np.deg2rad([-30.0, 30.0, 60.0, -80.0, -30.0, 70.0, 0.0])  # elbow turned to the -y side
STROKE = 0.25
BOX_CENTRE = (0.10, 0.15, 0.80)  # base frame [m]
BOX_HALF = (0.10, 0.15, 0.20)


def layout() -> CellLayout:
    base = CellLayout().robot_base()
    return cell_layout(obstacles=(Box(tuple(np.add(BOX_CENTRE, base).tolist()), BOX_HALF, "box"),))


def run(out: Path, seed: int = 0, duration: float | None = None, console: Console | None = None) -> dict:
    console = console or Console()
    model = hand_model()
    q0 = start_configuration(model, np.array(START), Q_HINT)
    max_time = 8.0 if duration is None else float(duration)
    stroke = (Stroke((0.0, 1.0, 0.0), STROKE, force=18.0),)
    with phase(console, "calibrating the TCP accelerometer on the twin (Appendix C)", compiles=True):
        calib = calibrate_accelerometer(model, seed)
    cell = layout()
    trials = [Trial(k, stroke, q0, seed, layout=cell, max_time=max_time) for k in ("contact", "precise", "joint")]
    contact, blind, joint = run_trials(trials, console, "handguide-contact")
    mc, mb, mj = (stroke_metrics(x, calib) for x in (contact, blind, joint))
    metrics = {k: mc[k] for k in SCENARIO_KEYS}
    metrics.update(
        {
            "travel_mm": mc["strokes"][0]["travel_mm"] if mc["strokes"] else 0.0,
            "contact_time_s": float(np.sum(contact["contact_n"] > 0.0) * 1e-3),
            "baseline_offaxis_deviation_max_mm": mj["offaxis_deviation_max_mm"],
            "baseline_vibration_max_mps2": mj["vibration_max_mps2"],
            "baseline_contact_force_max_n": mj["contact_force_max_n"],
            "baseline_joint_limit_violations": mj["joint_limit_violations"],
            "without_nullspace_offaxis_deviation_max_mm": mb["offaxis_deviation_max_mm"],
            "without_nullspace_contact_force_max_n": mb["contact_force_max_n"],
            "without_nullspace_travel_mm": mb["strokes"][0]["travel_mm"] if mb["strokes"] else 0.0,
            "without_nullspace_commands_refused": int(blind["refused"][-1]),
            "seed": seed,
            "real_time_factor": real_time_factor([contact, blind, joint]),
        }
    )
    labels = ("null-space contact (sec. 4.2)", "precise, no null-space", "joint-level baseline")
    figs = [
        ("Joint angles (Fig. 4.26)", fig_joints([contact], labels[:1])),
        ("External torques and contact torques (Fig. 4.27)", _fig_torques(contact)),
        (
            "Hand-guiding force in the base frame and TCP position (Figs. 4.28-4.29)",
            fig_positions(contact, "null-space contact navigation"),
        ),
        ("Actual path in the xy and zy planes (Figs. 4.30-4.31)", fig_paths([contact], labels[:1], "contact")),
        (
            "The same stroke with and without the null-space controller, and joint-level",
            fig_paths([contact, blind, joint], labels, "comparison"),
        ),
        ("Contact force with the box", _fig_contact([contact, blind, joint], labels)),
    ]
    summary = (
        f"A 250 mm stroke along base +y (thesis Fig. 4.24) by the simulated operator (seed {seed}); the upper arm "
        "meets a fixed box. Contact torques are the twin's external joint torques minus the F/T wrench (eqs. "
        "4.25-4.28); the null-space velocity N K tau_c (eq. 4.29) enters Alg. 4.1 through its initial value "
        "(eq. 4.31)."
    )
    write_report(
        Path(out),
        "Precision hand-guiding with null-space contact navigation (thesis sec. 4.2)",
        metrics,
        figs,
        summary,
        console=console,
    )
    console.print(
        f"handguide-contact: off-axis deviation {metrics['offaxis_deviation_max_mm']:.3f} mm over "
        f"{metrics['travel_mm']:.0f} mm, contact force max {metrics['contact_force_max_n']:.1f} N, joint-limit "
        f"violations {metrics['joint_limit_violations']}; without null space "
        f"{metrics['without_nullspace_contact_force_max_n']:.0f} N and "
        f"{metrics['without_nullspace_travel_mm']:.0f} mm; "
        f"cycle p50 {metrics['cycle_us_p50']:.0f} µs",
        highlight=False,
    )
    return metrics


def _fig_torques(log) -> Figure:
    fig = Figure(figsize=(10, 6), layout="constrained")
    a, b = fig.subplots(2, 1, sharex=True)
    for i in range(log["tau_ext"].shape[1]):
        a.plot(log["t"], log["tau_ext"][:, i], label=f"tau_ex {i + 1}")
        b.plot(log["t"], log["tau_c"][:, i], label=f"tau_c {i + 1}")
    a.set(ylabel="external torque [N m]", title="External joint torques (eq. 4.25)")
    b.set(xlabel="time [s]", ylabel="contact torque [N m]", title="Contact torques after compensation (eq. 4.28)")
    a.legend(fontsize=7, ncol=7)
    b.legend(fontsize=7, ncol=7)
    return fig


def _fig_contact(logs, labels) -> Figure:
    fig = Figure(figsize=(10, 3.5), layout="constrained")
    ax = fig.subplots()
    for log, lab in zip(logs, labels):
        ax.plot(log["t"], log["contact_n"], label=lab)
    ax.set(xlabel="time [s]", ylabel="contact force [N]", yscale="symlog", title="Robot-box contact force (MuJoCo)")
    ax.legend(fontsize=8)
    return fig
