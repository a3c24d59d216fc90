"""``safecobot run idle-cell``: the cell idling while the coworker walks around the table.

The robot holds its home pose; the coworker walks laps around the robot table; the laser
scanner (15 Hz, 811 beams), the five IMUs (100 Hz) and the TCP accelerometer (1 kHz) are sampled
with ground truth, and the robot-human capsule distance is computed at 100 Hz. The twin runs
1 kHz control cycles as fast as it can, from one sensor sample to the next in one compiled
call (``TwinRobot.step(n)``), and reports how much faster than real time it ran and
``missed_deadlines``: the stretches between samples that took longer in wall time than the
time they simulate (where a real-time run would have fallen behind).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ... import geometry, kinematics, robots
from ...sim import Recorder, TwinRobot
from ...sim.coworker import Coworker, table_laps
from ...sim.imus import EefAccelerometer, ImuSet
from ...sim.scanner import LaserScanner, ScannerConfig, scanner_mjcf_part
from .._progress import bar, phase, warm_up
from ..report import write_report
from ._snapshots import renderer_or_none

#: What ``safecobot run idle-cell`` runs, in one line (``safecobot run --help``).
SUMMARY = "the robot holds its pose while the coworker walks laps: twin speed, sensor rates, distance"

DEFAULT_DURATION = 30.0
DISTANCE_EVERY = 10  # cycles: 100 Hz distance and joint logging


def run(out: Path, seed: int = 0, duration: float | None = None, console: Console | None = None) -> dict:
    console = console or Console()
    duration = DEFAULT_DURATION if duration is None else float(duration)
    model = robots.iiwa14("media_flange_electric")
    coworker = Coworker(script=table_laps(duration), seed=seed)
    scan_cfg = ScannerConfig()
    with warm_up(console):
        _warm_up(model, coworker, scan_cfg)
    with phase(console, "building the cell (twin, laser scanner, IMUs, accelerometer)"):
        twin = TwinRobot(model, parts=(scanner_mjcf_part(scan_cfg),), coworker=coworker, q0=robots.HOME)
        scanner = LaserScanner(twin.mj, scan_cfg, seed=seed)
        imus = ImuSet(twin.mj, seed=seed)
        accel = EefAccelerometer(twin.mj, seed=seed)  # 1 kHz, from the twin's per-cycle sensor log
    base = np.concatenate([twin.layout.robot_base()] * 2 + [[0.0]])  # shifts a capsule row to the world frame
    query = geometry.PairwiseQuery(len(model.capsules), len(coworker.radius))
    twin.command_joint_positions(robots.HOME)  # hold the pose: the target persists
    dt = twin.period
    steps = int(round(duration / dt))
    # Preallocated records, filled in place (Recorder calls would cost more than the sensors).
    log = np.empty((steps, twin.mj.nsensordata))  # every cycle's sensor data (joint torques, F/T, accelerometer)
    ticks = steps // DISTANCE_EVERY + 1
    n_scan_max = int(math.ceil(duration * scan_cfg.rate)) + 2
    scan_t, (scan_r, scan_true) = np.empty(n_scan_max), np.empty((2, n_scan_max, scanner.n_beams))
    imu_t, (imu_q, imu_true) = np.empty(ticks + 1), np.empty((2, ticks + 1, len(imus.names), 4))
    joint_t, joints = np.empty(ticks), np.empty((ticks, model.n))
    late_chunks = 0
    worst = 0.0
    n_scans = n_imu = n_joint = 0
    renderer = renderer_or_none(twin.mj, console, lookat=(0.0, 0.0, 0.9), distance=4.5, elevation=-35.0)
    snap_every = max(1, steps // 8)
    render_s = 0.0
    c = 0  # cycles done
    wall0 = time.perf_counter()
    with bar(console, "idle-cell", duration) as progress:
        while c < steps:
            # run to the next cycle at which a sensor samples: the 100 Hz grid or the scanner
            nxt = min(
                steps, (c // DISTANCE_EVERY + 1) * DISTANCE_EVERY, c + scanner.cycles_until_due(twin.data.time, dt)
            )
            n = nxt - c
            c0 = time.perf_counter()
            twin.step(n, sensor_log=log[c:nxt])
            c = nxt
            t = twin.data.time
            if scanner.is_due(t):
                scan = scanner.scan(twin.data)
                scan_t[n_scans], scan_r[n_scans], scan_true[n_scans] = t, scan.ranges, scan.true_ranges
                n_scans += 1
            if imus.is_due(t):
                reading = imus.read(twin.data)
                imu_t[n_imu], imu_q[n_imu], imu_true[n_imu] = t, reading.quat_wxyz, reading.true_quat_wxyz
                n_imu += 1
            if c % DISTANCE_EVERY == 0:
                joint_t[n_joint], joints[n_joint] = t, twin.joint_positions()
                n_joint += 1
            used = time.perf_counter() - c0
            if used > n * dt:  # this stretch of cycles took longer than the real time it simulates
                late_chunks += 1
            worst = max(worst, used / n)
            if renderer is not None and c % snap_every < n:  # report frames: not part of the cell's time budget
                r0 = time.perf_counter()
                renderer.add_frame(twin.data)
                render_s += time.perf_counter() - r0
            if c % 1000 < n:
                progress.update(t)
    ta, acc, acc_true = accel.read_log(dt * np.arange(1, steps + 1), log)  # the 1 kHz accelerometer, in one go
    wall = time.perf_counter() - wall0 - render_s
    # Ground-truth metrics after the run: the coworker's pose is a function of time, the joints are recorded.
    m0 = time.perf_counter()
    dist, torso = np.empty(n_joint), np.empty((n_joint, 2))
    for i in range(n_joint):
        res, start, end = _robot_human_distance(query, model, joints[i], base, coworker, joint_t[i])
        dist[i], torso[i] = res.distance, 0.5 * (start[0, :2] + end[0, :2])
    metrics_s = time.perf_counter() - m0
    with phase(console, "writing the recording, the animation and the report"):
        rec = Recorder()
        rec.record_block("joints", joint_t[:n_joint], joints[:n_joint])
        rec.record_block("distance", joint_t[:n_joint], dist)
        rec.record_block("human/torso_xy", joint_t[:n_joint], torso)
        rec.record_block("scan/ranges", scan_t[:n_scans], scan_r[:n_scans])
        rec.record_block("scan/true_ranges", scan_t[:n_scans], scan_true[:n_scans])
        rec.record_block("imu/quat_wxyz", imu_t[:n_imu], imu_q[:n_imu])
        rec.record_block("imu/true_quat_wxyz", imu_t[:n_imu], imu_true[:n_imu])
        rec.record_block("tcp_acc", ta, acc)
        rec.record_block("tcp_acc_true", ta, acc_true)
        rec.event(twin.time(), "end", steps=steps)
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        rec.save(out / "recording.npz")
        snapshot = None
        if renderer is not None:
            renderer.add_frame(twin.data)
            renderer.save_gif(out / "cell.gif", fps=4)
            snapshot = renderer.frames[len(renderer.frames) // 2]
            renderer.close()

        q_err = np.abs(joints[:n_joint] - robots.HOME).max()
        metrics = {
            "real_time_factor": duration / wall,
            "missed_deadlines": late_chunks,
            "steps": steps,
            "wall_time_s": wall,
            "render_time_s": render_s,
            "metrics_time_s": metrics_s,
            "worst_cycle_s": worst,
            "tcp_acc_samples": int(rec.series("tcp_acc").t.size),
            "simulated_s": twin.time(),
            "scans": n_scans,
            "imu_samples": n_imu,
            "min_robot_human_distance_m": float(dist.min()),
            "max_joint_deviation_rad": float(q_err),
            "seed": seed,
        }
        figures = _figures(rec, scanner, snapshot, coworker)
        write_report(
            out,
            "Idle cell: coworker walking around the holding robot",
            metrics,
            figures,
            f"The iiwa 14 holds its home pose while the coworker walks laps around the table for {duration:g} s; "
            "the twin steps at 1 kHz with the laser scanner at 15 Hz, five IMUs at 100 Hz and the "
            "robot-human capsule distance at 100 Hz. Recording: recording.npz; animation: cell.gif.",
        )
    console.print(
        f"idle-cell: {metrics['real_time_factor']:.1f}x real time, {late_chunks} missed deadlines, "
        f"min distance {metrics['min_robot_human_distance_m']:.3f} m",
        highlight=False,
    )
    return metrics


def _warm_up(model, coworker: Coworker, scan_cfg: ScannerConfig) -> None:
    """Compile (or load from Numba's cache) every kernel the loop uses, on a throwaway cell, so the
    real-time factor measures the run and not one-off compilation."""
    twin = TwinRobot(model, parts=(scanner_mjcf_part(scan_cfg),), coworker=coworker, q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    log = np.empty((2, twin.mj.nsensordata))
    twin.step(2, sensor_log=log)
    EefAccelerometer(twin.mj).read_log(np.array([0.001, 0.002]), log)
    LaserScanner(twin.mj, scan_cfg).scan(twin.data)
    ImuSet(twin.mj).read(twin.data)
    query = geometry.PairwiseQuery(len(model.capsules), len(coworker.radius))
    _robot_human_distance(query, model, twin.joint_positions(), np.zeros(7), coworker, 0.0)


def _robot_human_distance(query, model, q, base, coworker: Coworker, t: float):
    """Fill ``query`` with the robot's capsules at q (world frame: ``base`` (7,) shifts a row) and the
    coworker's at t; run it.

    Returns the :class:`~safecobot.geometry.PairwiseResult` and the coworker's capsule axes.
    """
    kinematics.capsule_table(model, q, out=query.a)
    query.a += base  # (7,): the base position added to both end points, radius unchanged
    b = coworker.capsule_table(t, out=query.b)
    return query.run(), b[:, 0:3], b[:, 3:6]


def _figures(rec: Recorder, scanner: LaserScanner, snapshot: np.ndarray | None, coworker: Coworker) -> list:
    dist = rec.series("distance")
    torso = rec.series("human/torso_xy")
    scans = rec.series("scan/ranges")
    fig1 = Figure(figsize=(11, 4.2), layout="constrained")
    a, b = fig1.subplots(1, 2)
    a.plot(dist.t, dist.values)
    a.set(xlabel="time [s]", ylabel="min robot-human distance [m]", title="Capsule distance (QR, 100 Hz)")
    a.grid(alpha=0.3)
    b.plot(torso.values[:, 0], torso.values[:, 1], lw=1, label="torso path (ground truth)")
    b.add_patch(_table_patch())
    ang = scanner.config.yaw + scanner.config.beam_angles()
    p = np.asarray(scanner.config.position)
    for idx in np.linspace(0, len(scans.t) - 1, 6).astype(int):  # echoes of six scans spread over the run
        r = scans.values[idx]
        ok = r > 0
        b.plot(
            p[0] + r[ok] * np.cos(ang[ok]),
            p[1] + r[ok] * np.sin(ang[ok]),
            ".",
            ms=2,
            label=f"scan echoes, t = {scans.t[idx]:.1f} s",
        )
    b.plot(*p[:2], "k^", label="scanner")
    b.set(xlabel="x [m]", ylabel="y [m]", title="Top view of the cell", aspect="equal", xlim=(-3, 3), ylim=(-3, 3))
    b.legend(fontsize=7, loc="lower left")
    figures = [("Robot-human distance over time, and the coworker's path with laser echoes (world frame)", fig1)]
    if snapshot is not None:
        fig2 = Figure(figsize=(6, 4.5), layout="constrained")
        ax = fig2.subplots()
        ax.imshow(snapshot)
        ax.set_axis_off()
        ax.set_title("Twin snapshot (offscreen render)")
        figures.append(("The simulated cell", fig2))
    return figures


def _table_patch():
    from matplotlib.patches import Rectangle

    return Rectangle((-0.6, -0.6), 1.2, 1.2, color="0.7", label="robot table")
