"""From a :class:`~.spec.CellSpec` to a running loop: the twin's or real devices, the perception,
the controller and the task, opened together and closed together.

:func:`open_cell` opens every device the spec names (the twin world in-process, or the KST robot,
the TiM and the IMU stream through :mod:`.devices`), and closes what it already opened when a
later step fails, so a bad cell leaves nothing running. The returned :class:`OpenCell` is a
context manager.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np

from .. import kinematics
from ..control import AvoidanceConfig, AvoidanceController, TaskStateMachine
from ..control.newton import NewtonAvoidanceController, SpatialParams
from ..errors import ConfigurationError
from ..safety import OccupancyConfig, SafetyShield, ShieldConfig
from ..safety.pfl_shield import PflShield
from .controller import JointVelocityController
from .fast import CompiledCellLoop
from .loop import CellLoop, loop_metrics, shield_metrics
from .metrics import measured_metrics, record_columns, task_completed, truth_metrics
from .perception import CellPerception
from .sources import ImuSample, ScanSample
from .spec import CellSpec, check_devices, robot_model
from .twin import (
    TwinImuSource,
    TwinScanSource,
    TwinTruth,
    TwinWorld,
    build_twin_world,
    coworker_dimensions,
    empty_cell_scans,
    fixtures,
    scanner_in_base,
)

log = logging.getLogger("safecobot.cell")

#: Report snapshots of the twin per run.
SNAPSHOTS = 6


def make_controller(spec: CellSpec, model, dt: float) -> JointVelocityController:
    """The spec's controller for ``model`` at cycle ``dt`` [s] (parameters checked by their config classes)."""
    params = dict(spec.controller.params)
    kind = spec.controller.kind
    where = f"{spec.source or spec.name}: [controller]"
    if kind == "avoidance":
        names = {f.name for f in dataclasses.fields(AvoidanceConfig)}
        _known(params, names, where)
        return AvoidanceController(model, AvoidanceConfig(**{"dt": dt, **params}))
    if kind == "newton":
        names = {f.name for f in dataclasses.fields(SpatialParams)}
        _known(params, names, where)
        return NewtonAvoidanceController(model, SpatialParams(**params), dt=dt, static_obstacles=fixtures(spec))
    raise ConfigurationError(f"{where} kind = {kind!r}: must be 'avoidance' or 'newton'")


def _known(params: dict, names: set, where: str) -> None:
    unknown = sorted(set(params) - names)
    if unknown:
        raise ConfigurationError(f"{where} unknown parameter {unknown[0]!r}; known: {', '.join(sorted(names))}")


def make_shield(spec: CellSpec, model, dt: float) -> SafetyShield | None:
    """The spec's safety shield for ``model`` at cycle ``dt`` [s]: None for ``mode = "off"``, the
    speed-and-separation shield for ``"ssm"``, the power-and-force-limiting one around it for
    ``"pfl"`` (a :class:`~safecobot.safety.SafetyShield` too; its default
    :class:`~safecobot.safety.pfl_shield.PflConfig`)."""
    if spec.shield.mode == "off":
        return None
    config = ShieldConfig(occupancy=OccupancyConfig(**dict(spec.shield.params)))
    if spec.shield.mode == "pfl":
        return PflShield(model, config, dt)
    return SafetyShield(model, config, dt)


def make_task(spec: CellSpec) -> TaskStateMachine | None:
    """Alg. 3.4's state machine over the spec's path (None for a hold point)."""
    if spec.task.path is None:
        return None
    return TaskStateMachine(spec.task.path, reach_tolerance=spec.task.reach_tolerance)


@dataclass
class OpenCell:
    """A cell ready to run: its loop, and for the twin its world and ground-truth observer."""

    spec: CellSpec
    loop: CellLoop
    world: TwinWorld | None = None
    truth: TwinTruth | None = None
    closers: list = field(default_factory=list)

    def close(self) -> None:
        """Close every device (in reverse order of opening; idempotent)."""
        while self.closers:
            close = self.closers.pop()
            try:
                close()
            except Exception as exc:  # noqa: BLE001 - closing goes on whatever one device raised
                log.warning("closing a device failed: %s", exc)

    def __enter__(self) -> OpenCell:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_cell(spec: CellSpec, seed: int = 0, *, snapshots: int | None = None, observers: tuple = ()) -> OpenCell:
    """Open the devices of ``spec`` and build its loop (see the module docstring).

    ``snapshots``: twin states kept for report pictures (default :data:`SNAPSHOTS` when the spec's
    logging asks for them); ``observers`` more loop observers (the live viewer).
    """
    check_devices(spec)
    if spec.simulated:
        return _open_twin(spec, seed, snapshots, observers)
    return _open_devices(spec, observers)


def calibration_heading(spec: CellSpec) -> float:
    """The coworker's heading in the calibration pose [rad]: the task's, else the start heading of the
    cell's coworker (the marked spot of ``[twin.coworker]``, where the served twin's coworker stands)."""
    heading = spec.task.calibration_heading
    return float(spec.twin.coworker.start[2] if heading is None else heading)


def _perception(spec: CellSpec, angles, rate, in_base) -> CellPerception:
    heading = calibration_heading(spec)
    return CellPerception(
        angles,
        in_base,
        rate,
        coworker_dimensions(spec),
        floor_z=-spec.twin.layout.table_height,
        calibration=spec.task.calibration,
        calibration_heading=heading,
        scan_max_age=spec.scanner.stale_after,
        imu_max_age=spec.imus.stale_after,
    )


def _open_twin(spec: CellSpec, seed: int, snapshots: int | None, observers: tuple) -> OpenCell:
    world = build_twin_world(spec, seed)
    twin = world.twin
    scans = TwinScanSource(world.scanner, twin, spec.scanner.stale_after)
    imus = TwinImuSource(world.imus, twin, spec.imus.stale_after)
    perception = _perception(spec, scans.angles, scans.rate_hz, scanner_in_base(spec, world.scan_config))
    perception.learn_background(empty_cell_scans(spec, world.scan_config, seed))
    if snapshots is None:
        snapshots = SNAPSHOTS if spec.logging.snapshots else 0
    truth = TwinTruth(world, snapshots, spec.duration, shielded=spec.shield.mode != "off")
    loop = CompiledCellLoop(  # compiled on the in-process twin (the Newton controller: the Python loop)
        twin,
        scans,
        imus,
        perception,
        make_controller(spec, world.model, twin.period),
        make_task(spec),
        hold_point=spec.task.hold_point,
        goal_pauses=spec.task.goal_pauses,
        observers=(truth, *observers),
        shield=make_shield(spec, world.model, twin.period),
    )
    return OpenCell(spec, loop, world, truth)


def _open_devices(spec: CellSpec, observers: tuple) -> OpenCell:
    """Real devices through :mod:`.devices`: ``open_robot(RobotSpec, model)`` -> a connected Robot
    with ``close()`` (and ``stop()``) whose ``period`` is the cycle it sustains; ``open_scanner(ScannerSpec,
    clock)`` and ``open_imus(ImuSpec, clock)`` -> streaming sources stamped on ``clock`` (the robot's
    ``time``); ``background_scans(source)`` -> scans (s, m) [m] of the empty cell, read before the loop
    starts (the served twin keeps its coworker out of the cell until the first servo command)."""
    from . import devices  # sockets and threads: only for real cells

    assert spec.scanner.mounting is not None  # check_devices
    model = robot_model(spec.robot)
    warm_up(spec, model)  # compile before the robot is in servo mode (a cold cache takes tens of seconds)
    opened = devices.open_devices(spec)
    try:
        robot, scans, imus = opened.robot, opened.scanner, opened.imus
        assert robot is not None and scans is not None and imus is not None  # an all-real cell
        x, y, _, yaw = spec.scanner.mounting
        perception = _perception(spec, scans.angles, scans.rate_hz, (x, y, yaw))
        perception.learn_background(devices.background_scans(scans))
        loop = CellLoop(
            robot,
            scans,
            imus,
            perception,
            make_controller(spec, model, robot.period),
            make_task(spec),
            hold_point=spec.task.hold_point,
            goal_pauses=spec.task.goal_pauses,
            observers=tuple(observers),
            shield=make_shield(spec, model, robot.period),
        )
    except BaseException:
        opened.close()  # halts and releases what was opened: nothing half started
        raise
    return OpenCell(spec, loop, None, None, [opened.close])


def warm_up(spec: CellSpec, model) -> None:
    """Run the perception and the controller once on a synthetic cell, so that their Numba kernels are
    compiled (or loaded from the cache) before a real robot waits on the loop."""
    angles = np.linspace(-0.75 * np.pi, 0.75 * np.pi, 271)
    p = _perception(spec, angles, 15.0, (0.6, 0.6, 0.8))
    ranges = np.full((3, angles.size), 4.0)
    p.learn_background(ranges)
    level = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
    p.begin(0.0)
    p.on_imus(ImuSample(level, 0.0, 0.0, 0.0, 0))
    ranges[0, 100:110] = 1.5  # legs in front of the background
    p.on_scan(ScanSample(ranges[0], p.calibration, p.calibration, p.calibration, 1))
    p.on_imus(ImuSample(level, p.calibration, p.calibration, p.calibration, 1))
    human, velocity = p.table()
    q = 0.5 * (model.q_min + model.q_max)
    ctrl = make_controller(spec, model, 1e-3)
    ctrl.step(q, np.zeros(model.n), kinematics.tcp_pose(model, q)[:3, 3], human, velocity, active=True)
    task = make_task(spec)
    if task is not None:
        task.step(1e-3, in_zone=False)


def cell_columns(cell: OpenCell) -> dict:
    """The run's 100 Hz columns: the twin's ground truth, or on a real cell the loop's own record."""
    if cell.truth is not None:
        return cell.truth.cols
    return record_columns(cell.loop.record, robot_model(cell.spec.robot), cell.loop.tick_cycles)


def cell_metrics(cell: OpenCell) -> dict:
    """metrics.json of a finished run: the loop's own figures, the ground truth (twin), real-time factor."""
    loop = cell.loop
    out = loop_metrics(loop)
    out.update(shield_metrics(loop, cell.spec.shield.mode))
    rec = loop.record
    simulated = float(rec.column("t")[-1] - rec.column("t")[0] + loop.period) if rec.size else 0.0
    cols = cell_columns(cell)
    tcp_last = cols["tcp"][-1] if cols["tcp"] else np.full(3, math.nan)
    done = task_completed(cell.spec, loop.task, tcp_last)
    if cell.truth is not None:
        out.update(truth_metrics(cell.spec, cols, done))
    else:
        out.update(measured_metrics(cell.spec, cols, done))
    out["simulated_s" if cell.truth is not None else "run_s"] = simulated
    out["wall_time_s"] = loop.stats.wall_time_s
    out["real_time_factor"] = simulated / loop.stats.wall_time_s if loop.stats.wall_time_s > 0 else math.inf
    return out


__all__ = [
    "SNAPSHOTS",
    "OpenCell",
    "calibration_heading",
    "cell_columns",
    "cell_metrics",
    "warm_up",
    "make_controller",
    "make_task",
    "open_cell",
]
