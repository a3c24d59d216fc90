"""The closed loop behind the avoidance scenarios (thesis tests 1-3) on the twin.

Every 1 ms cycle: the perception (laser scans at 15 Hz -> people, IMUs at 100 Hz -> arms,
fused into capsules and velocities, :mod:`safecobot.perception`) gives the controller the
coworker as it perceives him or her; the task state machine (Alg. 3.4) moves the goal; the
avoidance controller (sec. 3.3.5) turns both into joint velocities for the twin. The controller
never sees ground truth; the metrics do: true robot-human distance, contact, the ISO/TS 15066
protective separation distance, path deviation, TCP speed, control step time.

When the perception is stale (a sensor stopped) the robot is commanded to stand still until it
is fresh again: the perceived pose is flagged, never used as if it were current.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from rich.console import Console

from ... import geometry, kinematics, robots
from ...control import AvoidanceConfig, AvoidanceController, TaskPath, TaskStateMachine
from ...perception import body_dimensions
from ...perception.fusion import FusionConfig, HumanPoseEstimator, laser_filter_delay
from ...perception.imu_calibration import calibrate_imus, calibration_pose_orientations
from ...perception.laser import LaserConfig, LaserPipeline
from ...robots import RobotModel
from ...sim import (
    CellLayout,
    Coworker,
    ImuSet,
    LaserScanner,
    ScannerConfig,
    TwinRobot,
    capsule_fixtures_part,
    scanner_mjcf_part,
)
from .._progress import bar, phase, warm_up_text
from ..report import write_report
from ._snapshots import renderer_or_none
from ._ssm import SsmParameters, protective_distance, violation_time

TICK = 10  # cycles: 100 Hz perception of the IMUs, logging
CALIBRATION = 1.0  # s standing at the marked spot: IMU calibration, then the robot may move
REACHED = 0.02  # m: the TCP has reached a segment end (the coworker's repulsion may hold it off a little)


@dataclass
class AvoidanceTask:
    """One scenario: the robot's task, the coworker's script and what to report."""

    name: str
    title: str
    summary: str
    path: TaskPath | None  # None: hold ``hold_point`` (test 2)
    hold_point: np.ndarray | None
    coworker_script: tuple
    coworker_start: tuple
    duration: float
    layout: CellLayout = field(default_factory=CellLayout)
    #: The robot (default: the iiwa 14 with the electric media flange).
    model: RobotModel = field(default_factory=lambda: robots.iiwa14("media_flange_electric"))
    #: Alg. 3.4's goal stops while the coworker is in the safety zone (test 3); tests 1 and 2 keep the
    #: attraction pole moving along the line and let the repulsion bend the path around the coworker.
    goal_pauses: bool = True
    #: Fixed capsules (k, 7) in the robot base frame (start, end, radius) [m], placed in the cell and
    #: handed to the controller factory; their true distance to the robot is reported too.
    static_obstacles: np.ndarray | None = None
    #: ``make_controller(model, dt, static_obstacles)`` -> an object with the avoidance controller's
    #: ``step(q, qd, goal, human, human_velocity, active=, out=) -> (qd, info)`` and ``info.d_min``;
    #: None: the thesis' avoidance controller (sec. 3.3.5).
    make_controller: Callable[[RobotModel, float, np.ndarray], Any] | None = None


def start_configuration(model, point) -> np.ndarray:
    """Joint positions with the TCP at ``point`` (base frame) and the home pose's orientation."""
    T = kinematics.tcp_pose(model, robots.HOME)
    T[:3, 3] = point
    return kinematics.inverse(model, T, robots.HOME).q


def run_task(
    task: AvoidanceTask,
    out: Path,
    seed: int,
    console: Console | None = None,
    config: AvoidanceConfig | None = None,
    observer=None,
) -> dict:
    """Run ``task`` on the twin; ``observer(obs)``, if given, is called at every logging tick (100 Hz)
    with a dict of plain arrays (robot base frame): ``t``, ``q``, ``human`` (k, 7) true coworker
    capsules, ``segment`` (2, 3) true minimum-distance points (robot, coworker), ``d_true`` [m],
    ``d0`` [m] (influence zone, nan before perception is ready), ``goal`` (3,), ``speed`` [m/s] and
    ``nominal`` (p, 3) path vertices (the live web viewer uses it)."""
    console = console or Console()
    model, layout = task.model, task.layout
    base = layout.robot_base()
    dims = body_dimensions(50, "male")
    start = task.path.start if task.path is not None else task.hold_point
    static = np.zeros((0, 7)) if task.static_obstacles is None else np.asarray(task.static_obstacles, float)
    scan_cfg = ScannerConfig.at_table_corner(layout)
    laser_cfg = LaserConfig()
    with phase(console, f"{task.name}: building the cell and learning the laser background", compiles=True):
        q0 = start_configuration(model, start)
        cw = Coworker(dims, task.coworker_script, seed=seed, start=task.coworker_start)
        parts = (scanner_mjcf_part(scan_cfg),) + ((capsule_fixtures_part(static, base),) if len(static) else ())
        twin = TwinRobot(model, layout, parts=parts, coworker=cw, q0=q0)
        scanner, imus = LaserScanner(twin.mj, scan_cfg, seed=seed), ImuSet(twin.mj, seed=seed)
        laser = LaserPipeline(
            scanner.angles,
            laser_cfg,
            scanner_in_base=(scan_cfg.position[0] - base[0], scan_cfg.position[1] - base[1], scan_cfg.yaw),
        )
        laser.learn_background(_empty_cell_scans(model, layout, scan_cfg, seed))
    if task.make_controller is not None:
        ctrl = task.make_controller(model, twin.period, static)
    else:
        ctrl = AvoidanceController(model, config or AvoidanceConfig(dt=twin.period))
    fixtures = geometry.PairwiseQuery(len(model.capsules), len(static)) if len(static) else None
    if fixtures is not None:
        fixtures.b[:] = static
    sm = TaskStateMachine(task.path, reach_tolerance=REACHED) if task.path is not None else None
    truth = geometry.PairwiseQuery(len(model.capsules), 7)
    shift = np.concatenate([base, base, [0.0]])

    dt = twin.period
    steps = int(round(task.duration / dt))
    calib, est, pose, pending = [], None, None, None
    table, hvel = np.zeros((0, 7)), np.zeros((0, 2, 3))
    qd_cmd = np.zeros(model.n)
    log: dict[str, list] = {
        k: []
        for k in ("t", "tcp", "goal", "d_true", "d_perceived", "r1", "r2", "fresh", "speed", "active", "d_fixture")
    }
    step_us = []
    held_stale = 0
    renderer = renderer_or_none(twin.mj, console, lookat=(0.6, 0.0, 1.2), distance=2.8, elevation=-20.0, azimuth=-100.0)
    frames = []
    wall0 = time.perf_counter()
    # the first cycles with perception and control compile their kernels on a first run: say so until then
    warming = True
    with bar(console, f"{task.name}: {warm_up_text(short=True)}", task.duration) as progress:
        for k in range(steps):
            t = twin.time()
            if scanner.is_due(t):
                det = laser.process(scanner.scan(twin.data).ranges, t)
                if est is not None:
                    est.update_laser(det)
                else:
                    pending = det
            if k % TICK == 0:
                q_imu = imus.read(twin.data).quat_wxyz
                if t < CALIBRATION:
                    calib.append(q_imu)
                else:
                    if est is None:
                        cal = calibrate_imus(
                            np.mean(calib, axis=0), calibration_pose_orientations(dims, task.coworker_start[2])
                        )
                        est = HumanPoseEstimator(
                            dims,
                            cal,
                            FusionConfig(
                                floor_z=-layout.table_height,
                                laser_filter_delay_s=laser_filter_delay(laser_cfg.alpha, scan_cfg.rate),
                            ),
                        )
                        if pending is not None:
                            est.update_laser(pending)
                    est.update_imus(t, q_imu)
                    pose = est.estimate(t)
                    table, hvel = _human_table(pose)
            q, qd = twin.joint_positions(), twin.joint_velocities()
            ready = (pose is not None and pose.fresh) or (pose is not None and not pose.present and not pose.stale)
            if ready:
                goal = sm.goal if sm is not None else task.hold_point
                active = sm.avoidance_active if sm is not None else True
                c0 = time.perf_counter()
                qd_cmd, info = ctrl.step(q, qd, goal, table, hvel, active=active, out=qd_cmd)
                step_us.append(1e6 * (time.perf_counter() - c0))
                if warming:
                    progress.describe(task.name)
                    warming = False
                if sm is not None:
                    if task.goal_pauses:
                        sm.step(dt, info)
                    else:
                        sm.step(dt, in_zone=False, tcp=info.eef)
            else:  # perception not ready or stale: stand still (never act on an old pose)
                qd_cmd[:] = 0.0
                held_stale += int(pose is not None)
            twin.command_joint_velocities(qd_cmd)
            twin.step()
            if k % TICK == 0:
                _log_truth(log, twin, model, cw, truth, shift, base, ctrl, sm, task, ready, fixtures)
                if observer is not None:
                    observer(_observation(log, twin, truth, shift, task, ctrl, ready))
            if renderer is not None and k % max(1, steps // 6) == 0:
                frames.append(renderer.snapshot(twin.data))
            if k % 1000 == 0:
                progress.update(t)
    wall = time.perf_counter() - wall0
    if renderer is not None:
        renderer.close()
    metrics = _metrics(task, log, step_us, sm, held_stale, wall)
    write_report(Path(out), task.title, metrics, _figures(task, log, frames), task.summary, console=console)
    console.print(
        f"{task.name}: min true distance {metrics['min_true_distance_m'] * 100:.1f} cm, contact "
        f"{metrics['contact']}, time below the SSM separation {metrics['ssm_violation_s']:.2f} s, task completed "
        f"{metrics['task_completed']}, control step p50 {metrics['control_step_us_p50']:.0f} µs",
        highlight=False,
    )
    return metrics


def _observation(log, twin, truth, shift, task, ctrl, ready) -> dict:
    nominal = (
        np.array([sg.start for sg in task.path.segments] + [task.path.end])
        if task.path is not None
        else np.asarray(task.hold_point, float).reshape(1, 3)
    )
    return {
        "t": log["t"][-1],
        "q": twin.joint_positions().copy(),
        "human": truth.b - shift,
        "segment": np.array([log["r1"][-1], log["r2"][-1]]),
        "d_true": log["d_true"][-1],
        "d0": float(ctrl.info.d0) if ready else math.nan,
        "goal": np.array(log["goal"][-1], float),
        "speed": log["speed"][-1],
        "nominal": nominal,
    }


def _empty_cell_scans(model, layout, scan_cfg, seed) -> np.ndarray:
    empty = TwinRobot(model, layout, parts=(scanner_mjcf_part(scan_cfg),), q0=robots.HOME)
    sc = LaserScanner(empty.mj, scan_cfg, seed=seed + 1000)
    return np.array([sc.scan(empty.data).ranges for _ in range(20)])


def _human_table(pose) -> tuple[np.ndarray, np.ndarray]:
    """(k, 7) capsules and (k, 2, 3) end-point velocities the controller sees."""
    rows, vel = [], []
    if pose.capsules is not None and pose.present:
        c = pose.capsules
        rows.append(np.column_stack([c.start, c.end, c.radius]))
        vel.append(np.stack([pose.velocity_start, pose.velocity_end], axis=1))
    for o in pose.others:
        rows.append(np.column_stack([o.start, o.end, o.radius]))
        vel.append(np.zeros((1, 2, 3)))
    if not rows:
        return np.zeros((0, 7)), np.zeros((0, 2, 3))
    return np.ascontiguousarray(np.vstack(rows)), np.ascontiguousarray(np.concatenate(vel))


def _log_truth(log, twin, model, cw, truth, shift, base, ctrl, sm, task, ready, fixtures=None) -> None:
    t = twin.time()
    q = twin.joint_positions()
    if fixtures is not None:
        kinematics.capsule_table(model, q, out=fixtures.a)
        log["d_fixture"].append(fixtures.run().distance)
    kinematics.capsule_table(model, q, out=truth.a)
    truth.a += shift
    cw.capsule_table(t - twin.period, out=truth.b)  # the pose the physics has
    res = truth.run()
    tcp = kinematics.tcp_pose(model, q)[:3, 3]
    v = kinematics.jacobian(model, q)[:3] @ twin.joint_velocities()
    log["t"].append(t)
    log["tcp"].append(tcp)
    log["goal"].append(sm.goal if sm is not None else task.hold_point)
    log["d_true"].append(res.distance)
    log["d_perceived"].append(ctrl.info.d_min if ready else math.nan)
    log["r1"].append(res.point_a - base)
    log["r2"].append(res.point_b - base)
    log["fresh"].append(ready)
    log["speed"].append(float(np.linalg.norm(v)))
    log["active"].append(sm.avoidance_active if sm is not None else True)


def _path_deviation(task, tcp: np.ndarray) -> float:
    if task.path is None:
        return float(np.max(np.linalg.norm(tcp - task.hold_point, axis=1)))
    best = np.full(len(tcp), np.inf)
    for seg in task.path.segments:
        a, b = seg.start, seg.end
        u = b - a
        s = np.clip((tcp - a) @ u / max(u @ u, 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(tcp - (a + s[:, None] * u), axis=1))
    return float(best.max())


def _metrics(task, log, step_us, sm, held_stale, wall) -> dict:
    t = np.array(log["t"])
    d = np.array(log["d_true"])
    r1, r2 = np.array(log["r1"]), np.array(log["r2"])
    n = r1 - r2
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    v1, v2 = np.gradient(r1, t, axis=0), np.gradient(r2, t, axis=0)
    v_r = -np.sum(v1 * n, axis=1)  # robot closest point towards the human
    v_h = np.sum(v2 * n, axis=1)  # human closest point towards the robot
    ssm = SsmParameters()
    s_p = protective_distance(v_h, v_r, ssm)
    tcp = np.array(log["tcp"])
    if task.path is None:
        done = bool(np.linalg.norm(tcp[-1] - task.hold_point) < REACHED)
    else:
        done = bool(sm.completed)
    perceived = np.array(log["d_perceived"], dtype=float)
    return {
        "min_true_distance_m": float(d.min()),
        "min_perceived_distance_m": float(np.nanmin(perceived)) if np.isfinite(perceived).any() else math.inf,
        "contact": bool(d.min() <= 0.0),
        "task_completed": done,
        "path_deviation_max_m": _path_deviation(task, tcp),
        "tcp_speed_max_mps": float(np.max(log["speed"])),
        "control_step_us_p50": float(np.median(step_us)),
        "control_step_us_p99": float(np.percentile(step_us, 99)),
        "ssm_violation_s": violation_time(t, d, s_p),
        "ssm_parameters": ssm.as_dict(),
        "cycles_held_for_stale_perception": int(held_stale),
        **(
            {
                "min_fixture_distance_m": float(np.min(log["d_fixture"])),
                "fixture_contact": bool(np.min(log["d_fixture"]) <= 0.0),
            }
            if log["d_fixture"]
            else {}
        ),
        "simulated_s": float(t[-1]),
        "wall_time_s": wall,
        "real_time_factor": float(t[-1]) / wall,
    }


def _figures(task, log, frames) -> list:
    t = np.array(log["t"])
    tcp, goal = np.array(log["tcp"]), np.array(log["goal"])
    fig = Figure(figsize=(11, 7), layout="constrained")
    a, b, c = fig.subplots(3, 1, sharex=True)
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
    if task.path is not None:
        pts = np.array([s.start for s in task.path.segments] + [task.path.end])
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


__all__ = ["CALIBRATION", "AvoidanceTask", "run_task", "start_configuration"]
