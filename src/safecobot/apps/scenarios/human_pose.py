"""``safecobot run human-pose``: the coworker's pose from the laser scanner and five IMUs (thesis sec. 3.2).

The iiwa holds its pose on the table; the laser scanner sits at the table corner (15 Hz, 811
beams, 20 mm noise) with furniture in its field (a side table's and a chair's legs, a cabinet);
the coworker wears the five IMUs (100 Hz, noise and heading drift, each in its own reference
frame). The coworker first stands still at a marked spot (IMU calibration, eq. 3.15), then
reaches, holds a forearm out, walks to 1, 2 and 3 m from the scanner, walks straight at it (one
leg hides the other) and across it. The background (furniture) is learned beforehand from
scans of the empty cell. Halfway, the scanner's connection drops for half a second, to show that
the estimate is flagged stale.

Perception sees the scans and IMU readings only; metrics use the twin's ground truth: torso
position error by distance band, elbow and wrist errors, detection rate, false positives from
the furniture, processing time per scan, and staleness flags.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ... import robots
from ...perception import body_dimensions
from ...perception.fusion import FusionConfig, HumanPoseEstimator, laser_filter_delay
from ...perception.imu_calibration import calibrate_imus, calibration_pose_orientations
from ...perception.laser import LaserConfig, LaserPipeline
from ...sim import (
    Box,
    CellLayout,
    Coworker,
    HoldForearmOut,
    ImuSet,
    LaserScanner,
    LowerArm,
    Reach,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)
from .._progress import bar, phase, warm_up
from ..report import write_report
from ._snapshots import renderer_or_none

#: What ``safecobot run human-pose`` runs, in one line (``safecobot run --help``).
SUMMARY = "the coworker's pose from the laser scanner and five IMUs among furniture, against ground truth"

START = (1.5, 1.0, math.pi)  # the marked calibration spot and heading (world frame)
OUTAGE = (14.0, 14.5)  # scanner connection lost [s]
TICK = 10  # cycles: 100 Hz IMU and evaluation


def furniture() -> tuple[Box, ...]:
    """Leg-like clutter at scanner height: a side table's four legs, a chair's four legs, a cabinet."""
    boxes = []
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        boxes.append(Box((3.4 + 0.3 * sx, 1.3 + 0.25 * sy, 0.35), (0.02, 0.02, 0.35), f"side_table_leg{i}"))
        boxes.append(Box((0.9 + 0.2 * sx, 2.9 + 0.2 * sy, 0.22), (0.015, 0.015, 0.22), f"chair_leg{i}"))
    boxes.append(Box((2.9, -0.6, 0.5), (0.25, 0.15, 0.5), "cabinet"))
    return tuple(boxes)


def coworker_script() -> tuple:
    return (
        Stand(1.5),  # calibration pose: upright, arms down, facing the robot
        Reach("left", (1.05, 0.75, 1.3), 1.2),
        LowerArm("left", 0.8),
        Walk(((2.05, 1.85),), speed=0.8),
        HoldForearmOut("right", 2.0),
        LowerArm("right", 0.8),  # ~2 m
        Walk(((2.75, 2.55),), speed=0.8),
        Stand(2.0, yaw=-2.4),  # ~3 m
        Walk(((1.35, 1.3),), speed=1.0),
        Stand(1.5),  # radially in
        Walk(((1.1, 2.2), (2.4, 0.9)), speed=1.1),
        Stand(1.5, yaw=math.pi),  # across
    )


def run(out: Path, seed: int = 0, duration: float | None = None, console: Console | None = None) -> dict:
    console = console or Console()
    dims = body_dimensions(50, "male")
    layout = CellLayout(obstacles=furniture())
    scan_cfg = ScannerConfig.at_table_corner(layout)
    model = robots.iiwa14("media_flange_electric")
    base = layout.robot_base()
    cw = Coworker(dims, coworker_script(), seed=seed, start=START)
    duration = cw.duration if duration is None else min(float(duration), cw.duration)

    with phase(console, "building the cell and learning the background (30 scans of the empty cell)", compiles=True):
        # Commissioning: the empty cell's scans give the background (furniture, table).
        empty = TwinRobot(model, layout, parts=(scanner_mjcf_part(scan_cfg),), q0=robots.HOME)
        empty_scanner = LaserScanner(empty.mj, scan_cfg, seed=seed + 100)
        background = np.array([empty_scanner.scan(empty.data).ranges for _ in range(30)])
        twin = TwinRobot(model, layout, parts=(scanner_mjcf_part(scan_cfg),), coworker=cw, q0=robots.HOME)
        twin.command_joint_positions(robots.HOME)
        scanner = LaserScanner(twin.mj, scan_cfg, seed=seed)
        imus = ImuSet(twin.mj, seed=seed)
        scanner_in_base = (scan_cfg.position[0] - base[0], scan_cfg.position[1] - base[1], scan_cfg.yaw)
        laser_cfg = LaserConfig()
        pipeline = LaserPipeline(scanner.angles, laser_cfg, scanner_in_base=scanner_in_base)
        pipeline.learn_background(background)
    with warm_up(console):
        warm = LaserPipeline(scanner.angles, laser_cfg, scanner_in_base=scanner_in_base)  # compile/load the kernels
        warm.learn_background(background)
        for k in range(6):  # scans with the coworker in them, so that every path of the tracker has run once
            warm.process(scanner.scan(twin.data).ranges, k / scan_cfg.rate)
        scanner.reset(seed=seed)

    dt = twin.period
    steps = int(round(duration / dt))
    calib_until = 1.0  # s of readings averaged in the calibration pose
    calib = []
    estimator = None
    rows = []  # per 10 ms: t, truth/estimate errors and flags
    scans = []  # per scan: t, distance to scanner, torso error, detected, false positives, µs
    path_true, path_est = [], []
    renderer = renderer_or_none(twin.mj, console, lookat=(1.5, 1.2, 0.6), distance=5.5, elevation=-40.0, azimuth=200.0)
    snapshot = None
    pending = None  # a laser result that arrived before the IMUs were calibrated
    c = 0
    wall0 = time.perf_counter()
    with bar(console, "human-pose", duration) as progress:
        while c < steps:
            nxt = min(steps, (c // TICK + 1) * TICK, c + scanner.cycles_until_due(twin.data.time, dt))
            twin.step(nxt - c)
            c = nxt
            t = twin.data.time
            if scanner.is_due(t):
                scan = scanner.scan(twin.data)
                if not OUTAGE[0] <= t < OUTAGE[1]:
                    p0 = time.perf_counter()
                    det = pipeline.process(scan.ranges, t)
                    us = 1e6 * (time.perf_counter() - p0)
                    scans.append(_score_scan(det, cw, t - dt, base, scan_cfg, us))
                    if estimator is not None:
                        estimator.update_laser(det)
                    else:
                        pending = det
            if imus.is_due(t):
                reading = imus.read(twin.data)
                if t < calib_until:
                    calib.append(reading.quat_wxyz)
                else:
                    if estimator is None:
                        cal = calibrate_imus(np.mean(calib, axis=0), calibration_pose_orientations(dims, START[2]))
                        estimator = HumanPoseEstimator(
                            dims,
                            cal,
                            FusionConfig(
                                floor_z=-layout.table_height,
                                laser_filter_delay_s=laser_filter_delay(laser_cfg.alpha, scan_cfg.rate),
                            ),
                        )
                        if pending is not None:
                            estimator.update_laser(pending)
                    estimator.update_imus(t, reading.quat_wxyz)
            if estimator is not None and c % TICK == 0:
                pose = estimator.estimate(t)
                rows.append(_score_pose(pose, cw, t - dt, base))
                path_true.append(cw.capsules(t - dt)[0][0, :2] - base[:2])
                path_est.append(pose.capsules.start[0, :2] if pose.capsules is not None else (np.nan, np.nan))
            if renderer is not None and snapshot is None and t >= 9.0:
                snapshot = renderer.snapshot(twin.data)
            if c % 1000 < TICK and c % TICK == 0:
                progress.update(t)
    wall = time.perf_counter() - wall0
    if renderer is not None:
        renderer.close()
    metrics = _metrics(np.array(rows), scans, duration, wall, seed)
    figures = _figures(np.array(rows), scans, np.array(path_true), np.array(path_est), layout, scan_cfg, base, snapshot)
    write_report(
        Path(out),
        "Human pose from the laser scanner and five IMUs",
        metrics,
        figures,
        "The coworker (ANSUR II P50 man) wears five IMUs and walks 1-3 m from the leg-height laser "
        "scanner among furniture, reaches and holds a forearm out; perception sees only scans and IMU "
        "readings, the metrics compare with the twin's ground truth. The scanner drops out for 0.5 s "
        f"at t = {OUTAGE[0]:g} s.",
        console=console,
    )
    console.print(
        f"human-pose: torso RMS {metrics['torso_rms_m']['all'] * 100:.1f} cm, limbs RMS "
        f"{metrics['limb_end_point_rms_m'] * 100:.1f} cm, detection {metrics['detection_rate'] * 100:.1f} %, "
        f"{metrics['false_positives_per_scan']:.3f} false positives/scan, scan p50 "
        f"{metrics['scan_processing_us_p50']:.0f} µs",
        highlight=False,
    )
    return metrics


def _score_scan(det, cw: Coworker, t_pose: float, base, scan_cfg, us: float) -> tuple:
    """(t, true distance from the scanner, torso error or nan, detected, false positives, µs)."""
    s, _, _ = cw.capsules(t_pose)
    truth = s[0, :2] - base[:2]
    dist = float(np.linalg.norm(s[0, :2] - np.asarray(scan_cfg.position[:2])))
    errs = [float(np.linalg.norm(np.asarray(p.torso_xy) - truth)) for p in det.people]
    hit = min(errs) if errs else math.nan
    detected = bool(errs) and hit < 0.3
    false_pos = sum(1 for x in errs if x >= 0.5)
    return (det.time, dist, hit if detected else math.nan, detected, false_pos, us)


def _score_pose(pose, cw: Coworker, t_pose: float, base) -> tuple:
    """(t, fresh, elbow/wrist errors (4,), torso error, elbow/wrist errors relative to the torso (4,))."""
    s, e, _ = cw.capsules(t_pose)
    if pose.capsules is None:
        return (pose.time, pose.fresh, *([math.nan] * 9))
    est, true = pose.capsules.end[1:5], e[1:5] - base
    limbs = np.linalg.norm(est - true, axis=1)
    torso_est, torso_true = pose.capsules.start[0, :2], s[0, :2] - base[:2]
    torso = float(np.linalg.norm(torso_est - torso_true))
    rel = est.copy()
    rel[:, :2] += torso_true - torso_est  # the IMU chain alone: the same torso for both
    return (pose.time, pose.fresh, *limbs.tolist(), torso, *np.linalg.norm(rel - true, axis=1).tolist())


def _rms(x) -> float:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else math.nan


def _metrics(rows: np.ndarray, scans: list, duration: float, wall: float, seed: int) -> dict:
    sc = np.array(scans, dtype=float)
    _, dist, err, det, fp, us = sc.T
    bands = {"1-2 m": (1.0, 2.0), "2-3 m": (2.0, 3.0), "all": (0.0, 9.0)}
    torso = {k: _rms(err[(dist >= lo) & (dist < hi)]) for k, (lo, hi) in bands.items()}
    in_outage = (rows[:, 0] >= OUTAGE[0] + 0.25) & (rows[:, 0] < OUTAGE[1])
    fresh = rows[:, 1].astype(bool)
    limbs = rows[fresh, 2:6]
    chain = rows[fresh, 7:11]
    return {
        "torso_rms_m": torso,
        "torso_error_p95_m": float(np.nanpercentile(err, 95)),
        "limb_end_point_rms_m": _rms(limbs),
        "limb_end_point_p95_m": float(np.nanpercentile(limbs, 95)),
        "limb_end_point_max_m": float(np.nanmax(limbs)),
        "limb_within_5cm_fraction": float(np.mean(limbs[np.isfinite(limbs)] < 0.05)),
        "limb_imu_chain_rms_m": _rms(chain),
        "limb_imu_chain_max_m": float(np.nanmax(chain)),
        "detection_rate": float(det.mean()),
        "false_positives_per_scan": float(fp.mean()),
        "scans_with_false_positive": int((fp > 0).sum()),
        "scans": len(sc),
        "scan_processing_us_p50": float(np.median(us)),
        "scan_processing_us_p99": float(np.percentile(us, 99)),
        "stale_flagged_in_outage": bool(in_outage.any() and not rows[in_outage, 1].astype(bool).any()),
        "fresh_fraction_outside_outage": float(rows[~in_outage, 1].astype(float).mean()),
        "limb_error_when_stale_max_m": float(np.nanmax(rows[~fresh, 2:6])) if (~fresh).any() else 0.0,
        "simulated_s": duration,
        "wall_time_s": wall,
        "real_time_factor": duration / wall,
        "seed": seed,
    }


def _figures(rows, scans, path_true, path_est, layout, scan_cfg, base, snapshot) -> list:
    from matplotlib.patches import Rectangle

    sc = np.array(scans, dtype=float)
    figs = []
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    a, b = fig.subplots(1, 2)
    a.plot(path_true[:, 0], path_true[:, 1], "k-", lw=1, label="true torso axis")
    a.plot(path_est[:, 0], path_est[:, 1], ".", ms=2, color="tab:red", label="estimate (laser + IMUs)")
    for box in layout.obstacles:
        a.add_patch(
            Rectangle(
                (box.pos[0] - box.half[0] - base[0], box.pos[1] - box.half[1] - base[1]),
                2 * box.half[0],
                2 * box.half[1],
                color="0.5",
            )
        )
    th = layout.table_half
    a.add_patch(Rectangle((-th[0], -th[1]), 2 * th[0], 2 * th[1], color="0.85", label="robot table"))
    a.plot(scan_cfg.position[0] - base[0], scan_cfg.position[1] - base[1], "k^", label="scanner")
    a.set(xlabel="x (robot base) [m]", ylabel="y [m]", title="Top view", aspect="equal")
    a.legend(fontsize=7, loc="lower left")
    ok = np.isfinite(sc[:, 2])
    pts = b.scatter(sc[ok, 0], 100 * sc[ok, 2], c=sc[ok, 1], s=6, cmap="viridis")
    fig.colorbar(pts, ax=b, label="distance from the scanner [m]")
    miss = ~sc[:, 3].astype(bool)
    b.plot(sc[miss, 0], np.zeros(miss.sum()), "rx", ms=4, label="person not detected")
    b.axhline(5.0, color="r", ls="--", lw=1, label="5 cm")
    b.axvspan(*OUTAGE, color="0.85", label="scanner outage")
    b.set(xlabel="time [s]", ylabel="torso error [cm]", title="Torso position error per scan")
    b.legend(fontsize=7)
    figs.append(("Coworker path and torso estimate; torso error per scan, coloured by distance", fig))

    fig = Figure(figsize=(11, 3.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    for k, name in enumerate(("left elbow", "left wrist", "right elbow", "right wrist")):
        a.plot(rows[:, 0], 100 * rows[:, 2 + k], lw=0.8, label=name)
    a.axhline(5.0, color="r", ls="--", lw=1)
    a.axvspan(*OUTAGE, color="0.85")
    a.set(xlabel="time [s]", ylabel="error [cm]", title="Limb end points (laser torso + IMUs)")
    a.legend(fontsize=7)
    b.hist(sc[:, 5], bins=40, color="tab:blue")
    b.axvline(200.0, color="r", ls="--", label="200 µs target")
    b.set(xlabel="µs per 811-beam scan", ylabel="scans", title="Laser processing time")
    b.legend(fontsize=7)
    figs.append(("Elbow and wrist errors over time; processing time per scan", fig))
    if snapshot is not None:
        fig = Figure(figsize=(6, 4.5), layout="constrained")
        ax = fig.subplots()
        ax.imshow(snapshot)
        ax.set_axis_off()
        figs.append(("The cell with furniture and the coworker (offscreen render)", fig))
    return figs
