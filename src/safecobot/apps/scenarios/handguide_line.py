"""``safecobot run handguide-line``: thesis sec. 4.1.10 tests 2-3 on the twin.

The simulated operator makes three 200 mm strokes at the handle, along base +x, +y and -z, first
with the precision hand-guiding (sec. 4.1, Alg. 4.1) and then, with the same seeded force profile,
with the joint-level baseline (a gravity-compensated joint admittance, as off-the-shelf hand
guiding). Reported: off-axis deviation of each stroke from its straight line, orientation drift,
joint smoothness, EEF vibration from the TCP accelerometer after the Appendix C gravity
compensation, and the control cycle time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.console import Console

from ...sim.operator import Stroke
from .._progress import phase
from ..report import write_report
from ._handguide_cell import (
    SCENARIO_KEYS,
    Trial,
    calibrate_accelerometer,
    fig_joints,
    fig_orientation,
    fig_paths,
    fig_positions,
    fig_vibration,
    hand_model,
    real_time_factor,
    run_trials,
    start_configuration,
    stroke_metrics,
)

#: What ``safecobot run handguide-line`` runs, in one line (``safecobot run --help``).
SUMMARY = "precision hand-guiding: three 200 mm strokes against a joint-level baseline"

START = (0.40, -0.10, 0.45)  # base frame [m]; strokes +x, +y, -z of 200 mm from here
STROKE = 0.2


def strokes(length: float = STROKE) -> tuple:
    return (Stroke((1.0, 0.0, 0.0), length), Stroke((0.0, 1.0, 0.0), length), Stroke((0.0, 0.0, -1.0), length))


def run(out: Path, seed: int = 0, duration: float | None = None, console: Console | None = None) -> dict:
    console = console or Console()
    model = hand_model()
    q0 = start_configuration(model, np.array(START))
    max_time = 30.0 if duration is None else float(duration)
    with phase(console, "calibrating the TCP accelerometer on the twin (Appendix C)", compiles=True):
        calib = calibrate_accelerometer(model, seed)
    trials = [
        Trial("precise", strokes(), q0, seed, max_time=max_time),
        Trial("joint", strokes(), q0, seed, max_time=max_time),
    ]
    precise, joint = run_trials(trials, console, "handguide-line")
    mp, mj = stroke_metrics(precise, calib), stroke_metrics(joint, calib)
    metrics = {k: mp[k] for k in SCENARIO_KEYS}
    metrics.update(
        {
            "baseline_offaxis_deviation_max_mm": mj["offaxis_deviation_max_mm"],
            "baseline_offaxis_deviation_push_max_mm": mj["offaxis_deviation_push_max_mm"],
            "baseline_orientation_drift_max_deg": mj["orientation_drift_max_deg"],
            "baseline_vibration_max_mps2": mj["vibration_max_mps2"],
            "baseline_vibration_rms_mps2": mj["vibration_rms_mps2"],
            "baseline_joint_jerk_rms_radps3": mj["joint_jerk_rms_radps3"],
            "baseline_joint_acc_max_radps2": mj["joint_acc_max_radps2"],
            "baseline_joint_limit_violations": mj["joint_limit_violations"],
            "deviation_ratio_baseline_over_precise": mj["offaxis_deviation_max_mm"]
            / max(mp["offaxis_deviation_max_mm"], 1e-9),
            "strokes_precise": mp["strokes"],
            "strokes_baseline": mj["strokes"],
            "seed": seed,
            "real_time_factor": real_time_factor([precise, joint]),
            "accelerometer_mounting_R_s_ef": np.round(calib, 6).tolist(),
        }
    )
    labels = ("precise (sec. 4.1)", "joint-level baseline")
    figs = [
        (
            "Precise hand-guiding: TCP position and hand-guiding force (Figs. 4.10, 4.14)",
            fig_positions(precise, "precise hand-guiding"),
        ),
        (
            "Joint-level baseline: TCP position and operator force (Fig. 4.15)",
            fig_positions(joint, "joint-level baseline"),
        ),
        (
            "Off-axis deviation of each stroke, precise against the baseline (Figs. 4.11-4.12)",
            fig_paths([precise, joint], labels, "path"),
        ),
        ("Precise only, magnified: off-axis deviation (Figs. 4.11-4.12)", fig_paths([precise], labels[:1], "precise")),
        ("EEF orientation (Figs. 4.16-4.17)", fig_orientation([precise, joint], labels)),
        ("Joint angles (Figs. 4.18-4.19)", fig_joints([precise, joint], labels)),
        ("EEF vibration after gravity compensation (Fig. 4.21)", fig_vibration([precise, joint], labels, calib)),
    ]
    summary = (
        f"Three 200 mm strokes (base +x, +y, -z) by a simulated operator (seed {seed}: misaligned push, slow "
        "wander, 8-12 Hz tremor, visual correction) with the precision hand-guiding of sec. 4.1 and, under the "
        "same force profile, a joint-level admittance baseline. Deviations are ground truth of the twin (TCP "
        "from the measured joints); the 'push' figures are the thesis' measure (deviation from the mean while "
        "the push is steady), the others span each stroke from rest to rest."
    )
    write_report(
        Path(out), "Precision hand-guiding on a line (thesis tests 2-3)", metrics, figs, summary, console=console
    )
    console.print(
        f"handguide-line: off-axis deviation precise {metrics['offaxis_deviation_max_mm']:.3f} mm "
        f"(steady push {metrics['offaxis_deviation_push_max_mm']:.3f} mm), baseline "
        f"{metrics['baseline_offaxis_deviation_max_mm']:.1f} mm; orientation drift "
        f"{metrics['orientation_drift_max_deg']:.3f} vs {metrics['baseline_orientation_drift_max_deg']:.1f} deg; "
        f"vibration {metrics['vibration_max_mps2']:.2f} vs {metrics['baseline_vibration_max_mps2']:.2f} m/s^2; "
        f"cycle p50 {metrics['cycle_us_p50']:.0f} µs",
        highlight=False,
    )
    return metrics
