"""Scenario output: ``metrics.json``, a self-contained ``report.html`` with embedded figures, and what
every metric means.

Every metric a report shows is explained in one line (what it is, its unit, and which direction is
good) from one glossary, :data:`GLOSSARY`; the same explanations go into ``metrics_help.json``
beside ``metrics.json`` (whose structure they leave alone). Nested metrics are named by path:
``ssm_parameters.reaction_time_s``, ``torso_rms_m.1-2 m``, ``leg_summary[0].planned_s``.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import re
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from rich.console import Console


@dataclass(frozen=True)
class Metric:
    """What a metric is (one line), its unit ("" for a count, a ratio or a flag) and which value is
    better: ``"lower"``, ``"higher"``, ``"true"``, ``"false"`` or ``"—"`` (neither: a setting, a
    count of what was done, a value to read against another)."""

    what: str
    unit: str = ""
    better: str = "—"


def _m(what: str, unit: str = "", better: str = "—") -> Metric:
    return Metric(what, unit, better)


# ------------------------------------------------------------------------------------------- glossary
_SSM = (
    "ISO/TS 15066 protective separation distance S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r, "
    "speed and separation monitoring (docs/avoidance-scenarios.md)"
)
_COMMON = {
    "seed": _m("seed of every random choice of the run (coworker, sensor noise, operator)"),
    "simulated_s": _m("simulated time of the run", "s"),
    "wall_time_s": _m("wall-clock time the run took (rendering of report frames excluded)", "s", "lower"),
    "wall_s": _m("wall-clock time the scenario took", "s", "lower"),
    "real_time_factor": _m(
        "simulated time / wall-clock time: above 1 the twin runs faster than real time", "", "higher"
    ),
    "scene": _m("scene variant of the run (--scene)"),
    "robot": _m("robot model the run used"),
}
_IDLE = {
    "missed_deadlines": _m(
        "stretches between two sensor samples that took longer in wall time than the time they simulate "
        "(where a real-time run would have fallen behind)",
        "",
        "lower",
    ),
    "steps": _m("1 kHz control cycles simulated"),
    "render_time_s": _m("wall time spent rendering the report's snapshots (not part of the run's time)", "s"),
    "metrics_time_s": _m("wall time spent computing the ground-truth distances after the run", "s"),
    "worst_cycle_s": _m(
        "longest wall time of one control cycle (worst stretch between samples, per cycle)", "s", "lower"
    ),
    "tcp_acc_samples": _m("samples of the simulated TCP accelerometer (1 kHz)"),
    "scans": _m("laser scans taken (15 Hz)"),
    "imu_samples": _m("readings of the five IMUs (100 Hz)"),
    "min_robot_human_distance_m": _m(
        "smallest true distance between the robot's and the coworker's capsules", "m", "higher"
    ),
    "max_joint_deviation_rad": _m("largest joint deviation from the held home pose", "rad", "lower"),
}
_AVOIDANCE = {
    "min_true_distance_m": _m(
        "smallest true (ground-truth) distance between any robot capsule and the coworker's seven capsules; "
        "0 or less is contact",
        "m",
        "higher",
    ),
    "min_perceived_distance_m": _m(
        "smallest distance the controller computed from the perceived coworker (laser + IMUs); "
        "compare with min_true_distance_m",
        "m",
    ),
    "contact": _m("whether a robot capsule touched the coworker's (true distance <= 0): a collision", "", "false"),
    "task_completed": _m(
        "whether the robot finished its task path (holding a point: the TCP back within 2 cm of it)", "", "true"
    ),
    "path_deviation_max_m": _m(
        "largest TCP distance from the nominal path (or the hold point): how far the avoidance detoured", "m"
    ),
    "tcp_speed_max_mps": _m("largest TCP speed", "m/s", "lower"),
    "control_step_us_p50": _m(
        "median time of one controller step (the compiled cell loop: inside the compiled code, with the task's "
        "step; elsewhere around the Python call)",
        "µs",
        "lower",
    ),
    "control_step_us_p99": _m("99th percentile of the controller step's time (as the median)", "µs", "lower"),
    "ssm_violation_s": _m(
        "time the true distance was below S_p, the " + _SSM + ". Unshielded run: S_p from the fixed "
        "ssm_parameters and the true closest-point speeds (a yardstick, not contact: the thesis' avoidance is a "
        "potential field, not SSM, and may pass closer than S_p without touching). Shielded run: at every 10 ms "
        "instant with the robot moving, the S_p the shield itself declared (its T_r, T_s, B, v_r, C, Z_d, Z_r) "
        "with v_h the coworker's true closest-point speed towards the robot: 0 means the shield kept what it "
        "claimed",
        "s",
        "lower",
    ),
    "ssm_violation_braking_s": _m(
        "shielded run: the part of ssm_violation_s with the shield braking (the stop already initiated, the robot "
        "still decelerating)",
        "s",
        "lower",
    ),
    "ssm_violation_retreat_s": _m(
        "shielded run: the part of ssm_violation_s with the shield letting a retreat through unchecked (the robot "
        "moving away from the coworker, v_r = 0, never slowed)",
        "s",
        "lower",
    ),
    "ssm_yardstick_violation_s": _m(
        "shielded run: the unshielded definition of ssm_violation_s (fixed ssm_parameters), for comparison",
        "s",
        "lower",
    ),
    "ssm_parameters.reaction_time_s": _m("T_r in S_p: sensing and processing time up to the stop command", "s"),
    "ssm_parameters.stop_deceleration_mps2": _m(
        "a_stop in S_p: the robot's braking at its closest point (gives T_s and B)", "m/s²"
    ),
    "ssm_parameters.intrusion_m": _m("C in S_p: how far a body part reaches in before it is seen", "m"),
    "ssm_parameters.human_uncertainty_m": _m("Z_d in S_p: the human position's uncertainty (laser scanner)", "m"),
    "ssm_parameters.robot_uncertainty_m": _m("Z_r in S_p: the robot position's uncertainty", "m"),
    "cycles_held_for_stale_perception": _m(
        "control cycles the robot was held still because the coworker's estimate was not fresh", "", "lower"
    ),
    "cycles_held_for_stale_sensor": _m(
        "control cycles the robot was held still because a sensor stream (scanner or IMUs) went stale", "", "lower"
    ),
    "stale_sensor_events": _m("times a sensor stream went stale during the run (each one held the robot)", "", "lower"),
    "cycles": _m("control cycles the loop ran"),
    "run_s": _m("loop time of the run on the robot's clock", "s"),
    "cycle_period_ms_p50": _m(
        "median period of the control loop on the robot's clock (1 ms on the twin; a DirectServo round trip on a "
        "real iiwa)",
        "ms",
    ),
    "cycle_period_ms_p99": _m("99th percentile of the control loop's period", "ms", "lower"),
    "deadline_miss_fraction": _m("share of cycles longer than 1.5 nominal periods", "", "lower"),
    "scan_latency_ms_p50": _m(
        "median age of a laser scan when the controller first acted on it (0 on the twin: a scan is taken in its "
        "cycle)",
        "ms",
        "lower",
    ),
    "imu_latency_ms_p50": _m("median age of an IMU reading when the controller first acted on it", "ms", "lower"),
    "shield": _m("the safety shield of the run: off, or ssm (speed and separation monitoring, docs/safety.md)"),
    "alpha_mean": _m(
        "mean scale the shield applied to the controller's commands while it ran (1: never slowed)", "", "higher"
    ),
    "cycles_shield_scaled": _m("control cycles in which the shield scaled the controller's command down", "", "lower"),
    "cycles_shield_braking": _m(
        "control cycles in which the shield braked or held the robot (its fail-safe trajectory)", "", "lower"
    ),
    "stops": _m("times the shield began to brake the robot to a stop (its fail-safe trajectory)", "", "lower"),
    "reaction_time_ms_p50": _m(
        "median T_r the shield used: max(newest scan's age + laser filter delay, newest IMU reading's age) + the "
        "loop's cycle + the robot's reaction (on KST its measured round trip, else its period)",
        "ms",
        "lower",
    ),
    "reaction_time_ms_max": _m("largest T_r the shield used (as the median)", "ms", "lower"),
    "task_time_s": _m(
        "loop time from the run's start to the task's completion (a path: its last goal reached; a hold point: "
        "the TCP back within the reach tolerance for the rest of the run, on the 10 ms ticks); NaN: not completed",
        "s",
        "lower",
    ),
    "shield_step_us_p50": _m("median time of one shield step (reachable occupancy, braking check)", "µs", "lower"),
    "shield_step_us_p99": _m("99th percentile of the shield step's time", "µs", "lower"),
    "contact_while_moving": _m(
        "whether the robot touched the coworker (true distance <= 0) while any robot point moved faster than "
        "0.01 m/s (a bound from the capsules' end-point speeds plus radius x joint-speed sum); a contact at "
        "standstill is the coworker walking into a still robot",
        "",
        "false",
    ),
    "min_fixture_distance_m": _m("smallest true distance between the robot and the fixed obstacles", "m", "higher"),
    "fixture_contact": _m("whether the robot touched a fixed obstacle", "", "false"),
}
_POSE = {
    "torso_rms_m": _m("RMS error of the torso position from the laser against ground truth", "m", "lower"),
    "torso_error_p95_m": _m("95th percentile of the torso position error", "m", "lower"),
    "limb_end_point_rms_m": _m(
        "RMS error of the elbows and wrists (laser torso + IMU chain) while the estimate is fresh", "m", "lower"
    ),
    "limb_end_point_p95_m": _m("95th percentile of the elbow and wrist errors", "m", "lower"),
    "limb_end_point_max_m": _m("largest elbow or wrist error", "m", "lower"),
    "limb_within_5cm_fraction": _m("fraction of elbow and wrist estimates within 5 cm of the truth", "", "higher"),
    "limb_imu_chain_rms_m": _m(
        "RMS error of the elbows and wrists with the true torso: the IMU chain alone", "m", "lower"
    ),
    "limb_imu_chain_max_m": _m("largest elbow or wrist error of the IMU chain alone", "m", "lower"),
    "detection_rate": _m("fraction of scans in which the coworker was detected within 0.3 m", "", "higher"),
    "false_positives_per_scan": _m(
        "detections 0.5 m or more away from the coworker, per scan (furniture taken for a person)", "", "lower"
    ),
    "scans_with_false_positive": _m("scans with at least one false detection", "", "lower"),
    "scan_processing_us_p50": _m("median time of the laser pipeline per scan", "µs", "lower"),
    "scan_processing_us_p99": _m("99th percentile of the laser pipeline's time per scan", "µs", "lower"),
    "stale_flagged_in_outage": _m("whether every estimate during the scanner outage was flagged stale", "", "true"),
    "fresh_fraction_outside_outage": _m("fraction of estimates flagged fresh outside the outage", "", "higher"),
    "limb_error_when_stale_max_m": _m(
        "largest elbow or wrist error among estimates flagged stale (what acting on them would have risked)", "m"
    ),
}
_METHODS = {
    "newton": "damped Newton (3.37)",
    "gd": "fixed-step gradient descent",
    "momentum": "gradient descent with momentum",
}
_NEWTON: dict[str, Metric] = {}
for _k, _name in _METHODS.items():
    _NEWTON[f"iterations_{_k}"] = _m(f"{_name}: iterations until the tip is within 2 cm of the goal", "", "lower")
    _NEWTON[f"status_{_k}"] = _m(
        f"{_name}: how the run ended (reached: the goal; capped: iteration cap; unsafe: into an obstacle)"
    )
    _NEWTON[f"alpha_{_k}"] = _m(f"{_name}: the largest step that stays safe, found by bisection")
    _NEWTON[f"min_clearance_{_k}_m"] = _m(
        f"{_name}: smallest distance of the arm to the circles on the way", "m", "higher"
    )
_NEWTON.update(
    {
        "gd_iteration_cap": _m("iteration cap of the gradient runs"),
        "ratio_gd_over_newton": _m("gradient descent iterations / Newton iterations (thesis: about 300)", "", "higher"),
        "ratio_momentum_over_newton": _m("momentum iterations / Newton iterations", "", "higher"),
        "newton_iteration_us": _m("time of one Newton step from Python", "µs", "lower"),
        "penetration": _m("whether any run passed into or through an obstacle", "", "false"),
        "test1.alpha": _m("test 1: the common step of the normalised Newton and gradient directions"),
        "test1.iterations": _m("test 1: iteration budget"),
        "test1.status_newton": _m("test 1: how the normalised Newton run ended"),
        "test1.status_gd": _m("test 1: how the normalised gradient run ended"),
        "test1.iterations_newton": _m("test 1: iterations of the normalised Newton run", "", "lower"),
        "test1.iterations_gd": _m("test 1: iterations of the normalised gradient run", "", "lower"),
        "test1.newton_min_last_link_distance_m": _m(
            "test 1: smallest distance rho - rho0 of the last link to a circle, Newton", "m", "higher"
        ),
        "test1.gd_min_last_link_distance_m": _m(
            "test 1: smallest distance rho - rho0 of the last link to a circle, gradient", "m", "higher"
        ),
        "test1.newton_joint1_reversals": _m("test 1: direction reversals of joint 1 (zig-zag), Newton", "", "lower"),
        "test1.gd_joint1_reversals": _m("test 1: direction reversals of joint 1 (zig-zag), gradient", "", "lower"),
        "test1.newton_joint1_total_variation_rad": _m("test 1: total travel of joint 1, Newton", "rad", "lower"),
        "test1.gd_joint1_total_variation_rad": _m("test 1: total travel of joint 1, gradient", "rad", "lower"),
        "targets.gd_over_newton_min": _m("target: gradient / Newton iterations at least this"),
        "targets.newton_iteration_us_max": _m("target: one Newton step below this", "µs"),
        "targets.met_ratio": _m("whether the iteration-ratio target was met (and Newton reached the goal)", "", "true"),
        "targets.met_time": _m("whether the Newton step-time target was met", "", "true"),
        "targets.met_no_penetration": _m("whether no run passed into an obstacle", "", "true"),
        "thesis.iterations_newton": _m("the thesis' figure: Newton iterations (Table 3.3)"),
        "thesis.iterations_gd": _m("the thesis' figure: gradient descent iterations (Table 3.3)"),
        "thesis.iterations_momentum": _m("the thesis' figure: momentum iterations (Table 3.3)"),
        "thesis.min_distance_gd_m": _m("the thesis' figure: smallest distance of the gradient run (Table 3.2)", "m"),
        "thesis.min_distance_newton_m": _m("the thesis' figure: smallest distance of the Newton run (Table 3.2)", "m"),
    }
)
_STROKE = {
    "axis": _m("the stroke's direction (base frame axis)"),
    "travel_mm": _m("distance the TCP travelled along the stroke", "mm"),
    "offaxis_deviation_max_mm": _m(
        "largest TCP distance from the stroke's straight line, from the push's start to 0.25 s after release",
        "mm",
        "lower",
    ),
    "offaxis_deviation_push_max_mm": _m(
        "the thesis' measure: largest TCP deviation from its mean while the push is steady", "mm", "lower"
    ),
    "orientation_drift_max_deg": _m(
        "largest rotation of the TCP from its orientation at the stroke's start", "deg", "lower"
    ),
    "duration_s": _m("time from the push's start to 0.25 s after its release", "s"),
}
_HANDGUIDE = {
    **{k: v for k, v in _STROKE.items() if k not in ("axis", "duration_s")},
    "vibration_max_mps2": _m(
        "largest TCP acceleration while moving, gravity-compensated (TCP accelerometer, Appendix C)", "m/s²", "lower"
    ),
    "vibration_rms_mps2": _m("RMS TCP acceleration while moving, gravity-compensated", "m/s²", "lower"),
    "joint_acc_max_radps2": _m(
        "largest joint acceleration (finite differences of the measured joints)", "rad/s²", "lower"
    ),
    "joint_jerk_rms_radps3": _m("RMS joint jerk (smoothness)", "rad/s³", "lower"),
    "contact_force_max_n": _m("largest robot-obstacle contact force (MuJoCo's contact solver)", "N", "lower"),
    "joint_limit_violations": _m(
        "control cycles with a joint beyond its limits plus commands the twin refused for a limit", "", "lower"
    ),
    "cycle_us_p50": _m("median time of one controller cycle from Python", "µs", "lower"),
    "cycle_us_p99": _m("99th percentile of the controller cycle's time from Python", "µs", "lower"),
    "limit_warning_s": _m("time the joint-limit warning (the thesis' yellow light) was on", "s", "lower"),
    "deviation_ratio_baseline_over_precise": _m(
        "off-axis deviation of the joint-level baseline / that of the precise hand-guiding", "", "higher"
    ),
    "accelerometer_mounting_R_s_ef": _m("the accelerometer's mounting rotation, calibrated on the twin (Appendix C)"),
    "contact_time_s": _m("time the arm was in contact with the box", "s"),
    "commands_refused": _m("joint position commands the twin refused (beyond a limit)", "", "lower"),
}
for _k, _v in _STROKE.items():
    _HANDGUIDE[f"strokes_precise[].{_k}"] = _m(f"per stroke, precise hand-guiding: {_v.what}", _v.unit, _v.better)
    _HANDGUIDE[f"strokes_baseline[].{_k}"] = _m(f"per stroke, joint-level baseline: {_v.what}", _v.unit, _v.better)
_PALLETIZE = {
    "cycle_time_s": _m("time of the whole palletising cycle on the twin, dwells included", "s", "lower"),
    "motion_time_s": _m("sum of the planned motion durations", "s", "lower"),
    "boxes": _m("boxes carried"),
    "legs": _m("legs run (a carry and a return per box)"),
    "segments_planned": _m("paths planned time-optimally (three per leg)"),
    "max_torque_ratio": _m("largest |tau| / tau_max measured on the twin (1: at the limit)", "", "lower"),
    "max_torque_ratio_per_joint": _m("largest |tau| / tau_max measured on the twin, per joint", "", "lower"),
    "planned_max_torque_ratio": _m("largest |tau| / tau_max of the plans (at most torque_fraction_planned)", ""),
    "torque_fraction_planned": _m("the planner's torque limit as a fraction of tau_max (a setting)"),
    "payload_blind_plan_torque_ratio": _m(
        "largest |tau| / tau_max the carry paths would demand had they been planned for the empty flange "
        "(above 1: infeasible; the reason to re-plan)"
    ),
    "velocity_fraction_planned": _m("the planner's speed limit as a fraction of qd_max (a setting)"),
    "saturated_cycles": _m("control cycles with a joint torque at 99.9 % of tau_max or more", "", "lower"),
    "max_speed_ratio": _m("largest |qd| / qd_max measured on the twin", "", "lower"),
    "max_tracking_error_rad": _m("largest distance between commanded and measured joints", "rad", "lower"),
    "max_settle_error_rad": _m("largest joint error left at the end of a segment's dwell", "rad", "lower"),
    "replan_ms_p50": _m("median time to re-plan one path with the new payload", "ms", "lower"),
    "replan_ms_max": _m("longest time to re-plan one path", "ms", "lower"),
    "grid_points": _m("grid points per path of the time-optimal planner"),
    "servo_kp": _m("stiffness of the twin's joint servos (a setting)", "N m/rad"),
    "servo_kv": _m("damping of the twin's joint servos (a setting)", "N m s/rad"),
    "labels": _m("the boxes' labels as read at the pick: ID, mass, centre of mass, inertia"),
    "leg_summary[].leg": _m("per leg: what it carries"),
    "leg_summary[].payload_kg": _m("per leg: the payload's mass", "kg"),
    "leg_summary[].planned_s": _m("per leg: planned motion time", "s", "lower"),
    "leg_summary[].executed_s": _m("per leg: time on the twin, dwells included", "s", "lower"),
    "leg_summary[].replan_ms": _m("per leg: time to plan each of its paths", "ms", "lower"),
}
_DEMO = {
    "samples": _m("samples along the joint motion"),
    "peak_torque_ratio": _m("largest |tau| / tau_max along the motion (RNEA)", "", "lower"),
    "peak_torque_Nm": _m("largest |tau| of each joint along the motion", "N m"),
    "peak_speed_ratio": _m("largest |qd| / qd_max along the motion", "", "lower"),
    "kinetic_energy_max_J": _m("largest kinetic energy 0.5 qd' M(q) qd along the motion", "J"),
    "ik_max_position_error_m": _m("largest TCP position error of the IK along the circle", "m", "lower"),
    "ik_mean_iterations": _m("mean iterations of the IK per circle point", "", "lower"),
    "ik_mean_time_s": _m("mean time of one IK solve", "s", "lower"),
}

#: Every metric the scenarios and the demo write: name -> Metric (names with ``[]`` stand for any
#: index of a list; prefixes ``baseline_`` and ``without_nullspace_`` name a metric of a comparison run).
GLOSSARY: dict[str, Metric] = {
    **_COMMON,
    **_IDLE,
    **_AVOIDANCE,
    **_POSE,
    **_NEWTON,
    **_HANDGUIDE,
    **_PALLETIZE,
    **_DEMO,
}

#: Prefixes of metrics of a comparison run: prefix -> which run.
VARIANTS = {
    "baseline_": "joint-level baseline (same operator force)",
    "without_nullspace_": "precise hand-guiding without the null-space controller",
}


def explain(name: str) -> Metric | None:
    """The :class:`Metric` of ``name`` (a flattened path such as ``strokes_precise[2].travel_mm``),
    or None when the glossary has no entry for it."""
    key = re.sub(r"\[\d+\]", "[]", name)
    if key in GLOSSARY:
        return GLOSSARY[key]
    for prefix, run in VARIANTS.items():
        if key.startswith(prefix):
            base = explain(key[len(prefix) :])
            return None if base is None else Metric(f"{run}: {base.what}", base.unit, base.better)
    parent, sep, leaf = key.rpartition(".")
    if sep and parent in GLOSSARY:  # a dict of bands or cases: torso_rms_m.1-2 m
        p = GLOSSARY[parent]
        return Metric(f"{p.what} ({leaf})", p.unit, p.better)
    return None


def flatten(metrics: dict, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(path, value) of every metric: nested dicts as ``a.b``, lists of dicts as ``a[i].b``; other
    lists stay one value."""
    for k, v in metrics.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from flatten(v, key + ".")
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            for i, item in enumerate(v):
                yield from flatten(item, f"{key}[{i}].")
        else:
            yield key, v


def unexplained(metrics: dict) -> list[str]:
    """The flattened names of ``metrics`` that the glossary does not explain (a test keeps this empty)."""
    return [k for k, _ in flatten(metrics) if explain(k) is None]


# ------------------------------------------------------------------------------------------- writing
def _json_safe(value):
    """Floats that are not finite would make invalid JSON: report them as strings, loudly."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and getattr(value, "shape", None) == ():
        return _json_safe(value.item())
    return value


def metric_help(metrics: dict) -> dict[str, dict[str, str]]:
    """``metrics_help.json``: flattened name -> {"what", "unit", "better"} of every metric in ``metrics``."""
    out = {}
    for k, _ in flatten(metrics):
        m = explain(k)
        out[k] = asdict(m) if m is not None else {"what": "(no description)", "unit": "", "better": "—"}
    return out


def write_report(
    out: Path,
    title: str,
    metrics: dict,
    figures: list[tuple[str, Figure]],
    summary: str = "",
    console: Console | None = None,
) -> Path:
    """Write ``out/metrics.json``, ``out/metrics_help.json``, one PNG per figure and ``out/report.html``
    embedding them, with a table of every metric (value, unit, meaning, better direction).

    Parameters
    ----------
    out : Path
        Output folder (created).
    title : str
        Report heading.
    metrics : dict
        JSON-able figures of merit; explained from :data:`GLOSSARY`.
    figures : list of (caption, matplotlib Figure)
    summary : str
        A short paragraph of what was run (plain text).
    console : rich Console, optional
        Shows the writing as a phase of the run.

    Returns
    -------
    Path
        ``out/report.html``.
    """
    if console is None:
        return _write(Path(out), title, metrics, figures, summary)
    from ._progress import phase

    with phase(console, f"writing report.html and {len(figures)} figures"):
        return _write(Path(out), title, metrics, figures, summary)


def _write(out: Path, title: str, metrics: dict, figures: list[tuple[str, Figure]], summary: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(_json_safe(metrics), indent=2))
    (out / "metrics_help.json").write_text(json.dumps(metric_help(metrics), indent=2, ensure_ascii=False))
    parts = [f"<h1>{html.escape(title)}</h1>"]
    if summary:
        parts.append(f"<p>{html.escape(summary)}</p>")
    for i, (caption, fig) in enumerate(figures):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        (out / f"figure{i + 1}.png").write_bytes(buf.getvalue())
        data = base64.b64encode(buf.getvalue()).decode()
        parts.append(
            f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    parts.append("<h2>Metrics</h2>")
    parts.append(
        "<p>Every metric with its unit, what it means and which value is better. Ground truth comes from the "
        "twin; the controllers never see it. The same explanations are in metrics_help.json.</p>"
    )
    rows = []
    for k, v in flatten(metrics):
        m = explain(k) or Metric("(no description)")
        rows.append(
            "<tr>"
            + "".join(f"<td>{html.escape(c)}</td>" for c in (k, _fmt(v), m.unit or "—", m.what, m.better))
            + "</tr>"
        )
    head = "".join(f"<th>{c}</th>" for c in ("metric", "value", "unit", "meaning", "better"))
    parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
        "img{max-width:100%}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;"
        "vertical-align:top;text-align:left}th{background:#f3f3f3}td:nth-child(2){white-space:nowrap}"
        "figcaption{color:#555;font-size:90%}"
    )
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{style}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = out / "report.html"
    path.write_text(page)
    return path


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


__all__ = ["write_report", "Metric", "GLOSSARY", "VARIANTS", "explain", "flatten", "unexplained", "metric_help"]
