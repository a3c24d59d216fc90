"""A cell described as data: which robot, scanner and IMUs, which task and controller, what to log.

:class:`CellSpec` is what a cell file (TOML, :mod:`.files`) becomes and what the runtime
(:mod:`.loop`, :mod:`.twin`, :mod:`.devices`) is built from. Every device is either simulated in
the twin (``kind="twin"`` / ``"sim"``) or real, named by an address: the iiwa's KST server
(``kst://HOST:PORT``), a SICK TiM (``tim://HOST:PORT``), the IMU UDP stream (``udp://BIND:PORT``).
The twin's own world (coworker script, fixtures, obstacles) sits in :class:`TwinSpec`; a real
cell ignores it.

Frames and units: the robot base frame (z up) for every pose and point of the task, metres,
radians, seconds; the twin's world frame only where named (obstacle boxes, the coworker's script).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import robots
from ..control import TaskPath
from ..errors import ConfigurationError
from ..robots import RobotModel
from ..sim import CellLayout

#: Robot models a cell may name (``robots.iiwa14``, ``robots.iiwa7``).
ROBOT_MODELS = ("iiwa14", "iiwa7")
#: TiM models whose beam layout and range the scanner spec knows.
TIM_MODELS = ("TiM551", "TiM561", "TiM571")
#: Controllers a cell may name.
CONTROLLERS = ("avoidance", "newton")


@dataclass(frozen=True)
class RobotSpec:
    """The arm: ``kind="twin"`` (simulated) or ``"kst"`` (a real iiwa's KST server at host:port)."""

    kind: str = "twin"
    model: str = "iiwa14"
    flange: str = "media_flange_electric"
    host: str = ""
    port: int = 30001


@dataclass(frozen=True)
class ScannerSpec:
    """The 2-D laser scanner: ``kind="sim"`` (in the twin) or ``"tim"`` (a SICK TiM at host:port).

    ``mounting`` is the scanner's pose in the robot base frame, ``(x [m], y [m], z [m], yaw [rad])``:
    the twin places its simulated scanner there, the perception uses it for either; None (twin only)
    puts it just outside the robot table's corner, 0.30 m above the floor, looking away from the table.
    ``stale_after`` [s]: a scan older than this stops the robot (three scans at 15 Hz; also the
    fusion's ``laser_max_age_s``).
    """

    kind: str = "sim"
    model: str = "TiM571"
    host: str = ""
    port: int = 2112
    mounting: tuple[float, float, float, float] | None = None
    stale_after: float = 0.2


@dataclass(frozen=True)
class ImuSpec:
    """The coworker's IMUs: ``kind="sim"`` (in the twin) or ``"udp"`` (the IMU stream bound to bind:port).

    ``mapping`` names, for a real stream, the sensor id worn on each body segment
    (``{"chest": 1, "upper_arm_left": 2, ...}``); ``stale_after`` [s] as for the scanner (five
    readings at 100 Hz; the fusion's ``imu_max_age_s``).
    """

    kind: str = "sim"
    bind: str = "127.0.0.1"
    port: int = 5005
    mapping: tuple[tuple[str, int], ...] = ()
    stale_after: float = 0.05


@dataclass(frozen=True)
class TaskSpec:
    """What the robot does: follow ``path`` (Alg. 3.4) or hold ``hold_point`` (base frame [m]).

    ``goal_pauses``: the goal stops while the coworker is in the safety zone (Alg. 3.4); False keeps
    it moving and lets the repulsion bend the path. ``calibration`` [s]: the coworker stands at the
    marked spot this long at the start (IMU calibration) before the robot may move.
    """

    path: TaskPath | None = None
    hold_point: tuple[float, float, float] | None = None
    goal_pauses: bool = True
    reach_tolerance: float = 0.02
    calibration: float = 1.0
    #: The coworker's heading at the calibration spot [rad], base frame (the calibration pose);
    #: None: the twin's coworker's start heading (0 on a real cell).
    calibration_heading: float | None = None
    #: Where the TCP starts (None: the start of the path, or the hold point).
    start: tuple[float, float, float] | None = None
    #: The taught program (JSON, :mod:`.files`) ``path`` was made from, as an absolute path; "" for none.
    program: str = ""

    def __eq__(self, other: object) -> bool:
        # by value: TaskPath compares by identity, its segments hold arrays
        if not isinstance(other, TaskSpec):
            return NotImplemented
        return all(
            _path_key(getattr(self, f.name)) == _path_key(getattr(other, f.name))
            if f.name == "path"
            else getattr(self, f.name) == getattr(other, f.name)
            for f in fields(self)
        )


@dataclass(frozen=True)
class ControllerSpec:
    """``kind`` (:data:`CONTROLLERS`) and its parameters (the fields of its config dataclass)."""

    kind: str = "avoidance"
    params: tuple[tuple[str, Any], ...] = ()


#: Shield modes a cell may name: none, ISO/TS 15066 speed-and-separation monitoring, and power and
#: force limiting where separation cannot be kept (:class:`safecobot.safety.pfl_shield.PflShield`).
SHIELD_MODES = ("off", "ssm", "pfl")


@dataclass(frozen=True)
class ShieldSpec:
    """The safety shield around the controller's command (:mod:`safecobot.safety`): ``mode`` (one of
    :data:`SHIELD_MODES`) and its settings (fields of :class:`safecobot.safety.OccupancyConfig`:
    the assumed human speeds [m/s] and margins [m])."""

    mode: str = "off"
    params: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class CoworkerSpec:
    """The twin's scripted coworker: start ``(x, y, heading)`` (world [m, m, rad]) and the script
    (:class:`~safecobot.sim.Walk`, :class:`~safecobot.sim.Stand`, :class:`~safecobot.sim.Reach`, ...)."""

    start: tuple[float, float, float] = (2.0, 0.0, math.pi)
    script: tuple = ()
    percentile: int = 50
    sex: str = "male"


@dataclass(frozen=True)
class TwinSpec:
    """The twin's world: cell layout (table, obstacle boxes), fixed capsules (k, 7) in the base frame, coworker."""

    layout: CellLayout = field(default_factory=CellLayout)
    fixtures: np.ndarray | None = None
    coworker: CoworkerSpec = field(default_factory=CoworkerSpec)

    def __eq__(self, other: object) -> bool:
        # by value: the fixtures are an array
        if not isinstance(other, TwinSpec):
            return NotImplemented
        a, b = self.fixtures, other.fixtures
        same = (a is None and b is None) or (
            a is not None and b is not None and np.shape(a) == np.shape(b) and np.array_equal(a, b)
        )
        return same and self.layout == other.layout and self.coworker == other.coworker


@dataclass(frozen=True)
class LogSpec:
    """What the run writes: ``out`` directory, ``snapshots`` (rendered twin images in the report)."""

    out: Path | None = None
    snapshots: bool = True


_MODEL_FACTORIES = {"iiwa14": robots.iiwa14, "iiwa7": robots.iiwa7}


def robot_model(spec: RobotSpec) -> RobotModel:
    """The :class:`~safecobot.robots.RobotModel` a robot spec names (model and media flange).

    Raises
    ------
    ConfigurationError
        An unknown model or flange.
    """
    if spec.model not in _MODEL_FACTORIES:
        raise ConfigurationError(f"robot model must be one of {', '.join(ROBOT_MODELS)}, got {spec.model!r}")
    try:
        return _MODEL_FACTORIES[spec.model](spec.flange)
    except (ValueError, KeyError) as exc:
        raise ConfigurationError(f"robot flange {spec.flange!r}: {exc}") from None


@dataclass(frozen=True)
class CellSpec:
    """A whole cell: devices, task, controller, the twin's world, logging, and how long to run [s]."""

    name: str
    title: str = ""
    summary: str = ""
    duration: float = 30.0
    robot: RobotSpec = field(default_factory=RobotSpec)
    scanner: ScannerSpec = field(default_factory=ScannerSpec)
    imus: ImuSpec = field(default_factory=ImuSpec)
    task: TaskSpec = field(default_factory=TaskSpec)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    shield: ShieldSpec = field(default_factory=ShieldSpec)
    twin: TwinSpec = field(default_factory=TwinSpec)
    logging: LogSpec = field(default_factory=LogSpec)
    #: Where the spec came from (a cell file's path), for messages; not part of the cell (not compared).
    source: str = field(default="", compare=False)

    @property
    def simulated(self) -> bool:
        """True when every device is the twin's (the compiled in-process loop may run it)."""
        return self.robot.kind == "twin" and self.scanner.kind == "sim" and self.imus.kind == "sim"


def _path_key(path: TaskPath | None) -> tuple | None:
    """A task path as plain values (points, speeds, flags, names), for comparing two specs."""
    if path is None:
        return None
    return (
        float(path.speed),
        tuple((tuple(s.start.tolist()), tuple(s.end.tolist()), s.speed, s.avoidance, s.name) for s in path.segments),
    )


def check_devices(spec: CellSpec, source: str = "", where: str = "") -> None:
    """All devices simulated (then the twin needs its coworker) or all real (then the scanner needs its mounting).

    Raises ConfigurationError starting with ``source`` (default the spec's) and ``where``.
    """
    kinds = {"robot": spec.robot.kind == "twin", "scanner": spec.scanner.kind == "sim", "imus": spec.imus.kind == "sim"}
    source = source or spec.source or spec.name
    at = f"{source}: {where}" if where else f"{source}:"
    if any(kinds.values()) and not all(kinds.values()):
        sim = [k for k, on in kinds.items() if on]
        real = [k for k, on in kinds.items() if not on]
        raise ConfigurationError(
            f"{at} a cell runs all on the twin or all on real devices, got simulated {', '.join(sim)} and real "
            f"{', '.join(real)}; to drive the twin over the real protocols start 'safecobot serve cell' and name "
            "all three of its addresses"
        )
    if spec.simulated and not spec.twin.coworker.script:
        raise ConfigurationError(
            f"{at} [twin.coworker] is missing: the twin's scanner and IMUs see its coworker; give its start and script"
        )
    if spec.scanner.kind == "tim" and spec.scanner.mounting is None:
        raise ConfigurationError(
            f"{at} [scanner].mounting is missing: a real scanner needs its pose in the robot base frame, "
            "mounting = { x = ..., y = ..., z = ..., yaw = ... } [m, rad]"
        )


__all__ = [
    "CONTROLLERS",
    "ROBOT_MODELS",
    "TIM_MODELS",
    "CellSpec",
    "ControllerSpec",
    "CoworkerSpec",
    "ImuSpec",
    "LogSpec",
    "RobotSpec",
    "SHIELD_MODES",
    "ScannerSpec",
    "ShieldSpec",
    "TaskSpec",
    "TwinSpec",
    "check_devices",
    "robot_model",
]
