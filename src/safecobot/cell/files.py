"""Cell files: a whole cell (devices, task, controller, the twin's world, logging) in TOML.

:func:`load_cell_file` reads a file (:mod:`tomllib`) and :func:`parse_cell` a decoded mapping into a
:class:`~safecobot.cell.CellSpec`; :func:`dump_cell` writes a spec back as TOML text that loads to an
equal spec. Every table and key is checked: an unknown key, a value of the wrong type or out of
range, a missing device or task raise :class:`~safecobot.errors.ConfigurationError` with one line
that names the file, the exact key and its value, and what is allowed::

    assembly.toml: [task.path].segments[2].speed = -0.1: must be a number > 0 m/s

A file that is not valid TOML (or not UTF-8) raises :class:`~safecobot.errors.FileFormatError`
(``where`` gives the line and column); a missing file the built-in ``FileNotFoundError``.

The tables (docs/cell.md has every key with its type, unit, default and frame):

- ``[cell]`` name, title, summary, duration [s];
- ``[robot]`` device ``"twin"`` or ``"kst://HOST:PORT"``, model, flange;
- ``[scanner]`` device ``"sim"`` or ``"tim://HOST:PORT"``, model, mounting {x, y, z, yaw} (robot base frame);
- ``[imus]`` device ``"sim"`` or ``"udp://BIND:PORT"``, mapping (body segment -> sensor id);
- ``[task]`` a ``[task.path]`` (start and segments with speed and avoidance flag), a ``hold`` point
  (or ``"home"``), or a ``program`` taught in the HMI (JSON); goal_pauses, calibration;
- ``[controller]`` kind ``"avoidance"`` (fields of :class:`~safecobot.control.AvoidanceConfig`) or
  ``"newton"`` (fields of :class:`~safecobot.control.newton.SpatialParams`);
- ``[twin]`` the twin's world: ``[twin.layout]`` (:class:`~safecobot.sim.CellLayout`, obstacle boxes),
  ``fixtures`` (capsules, base frame), ``[twin.coworker]`` (start, body, script);
- ``[logging]`` out, snapshots.

Every shipped scenario is a cell file in this package: :func:`packaged` loads one by name.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..control import AvoidanceConfig, Segment, TaskPath
from ..control.newton import SpatialParams
from ..control.program import load_program
from ..errors import ConfigurationError, FileFormatError, InputError, UnreachablePoseError
from ..interfaces.imu import THESIS_SENSOR_IDS
from ..perception import body_dimensions
from ..robots import FLANGE_HEIGHTS
from ..safety import OccupancyConfig
from ..sim import Box, CellLayout, Coworker, HoldForearmOut, LowerArm, Reach, Stand, Walk
from ._file_reader import REQUIRED, Reader, show
from ._file_writer import cell_text
from .addresses import SCHEMES, parse_address
from .imu_source import IMU_SEGMENTS  # the body segments that carry an IMU (thesis sec. 3.2.2)
from .spec import (
    CONTROLLERS,
    ROBOT_MODELS,
    SHIELD_MODES,
    TIM_MODELS,
    CellSpec,
    ControllerSpec,
    CoworkerSpec,
    ImuSpec,
    LogSpec,
    RobotSpec,
    ScannerSpec,
    ShieldSpec,
    TaskSpec,
    TwinSpec,
    check_devices,
    robot_model,
)

#: The tables of a cell file, in the order :func:`dump_cell` writes them.
TABLES = ("cell", "robot", "scanner", "imus", "task", "controller", "shield", "twin", "logging")
#: Default ports of the three device kinds when an address names none.
DEFAULT_PORTS = {scheme: port for scheme, (_, port, _) in SCHEMES.items()}
#: The coworker's script steps: cell-file ``kind`` -> segment class (:mod:`safecobot.sim.coworker`).
SCRIPT_KINDS = {"walk": Walk, "stand": Stand, "reach": Reach, "hold_forearm_out": HoldForearmOut, "lower_arm": LowerArm}
#: Controller kind -> the settings class whose fields its table may set.
CONTROLLER_SETTINGS: dict[str, type] = {"avoidance": AvoidanceConfig, "newton": SpatialParams}
#: Settings a cell file may not set: the control period is the loop's cycle (the twin's timestep, a
#: real robot's round trip), not a choice of the file.
_NOT_SETTABLE = {"dt"}

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_HOST_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")
_PACKAGE_CELLS = "cells"  # folder of the packaged cell files beside this module


# ============================================================================ files and packaged cells
def load_cell_file(path: str | Path) -> CellSpec:
    """Read and check the cell file at ``path``; relative paths in it are relative to its folder.

    Raises
    ------
    FileNotFoundError
        No such file (``IsADirectoryError``/``PermissionError`` for a folder or an unreadable file).
    FileFormatError
        Not UTF-8 or not valid TOML (``where``: line and column).
    ConfigurationError
        A key or value the cell cannot have (the message names file, key and value).
    """
    path = Path(path)
    return _parse_bytes(path.read_bytes(), str(path), path.parent)


def packaged_names() -> tuple[str, ...]:
    """Names of the cell files shipped in this package (every avoidance scenario's cell)."""
    folder = resources.files(__package__).joinpath(_PACKAGE_CELLS)
    return tuple(sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")))


def packaged(name: str) -> CellSpec:
    """The packaged cell ``name`` (e.g. ``"assembly"``; see :func:`packaged_names`)."""
    names = packaged_names()
    if name not in names:
        raise ConfigurationError(f"no packaged cell {name!r}; the package ships {', '.join(names)}")
    resource = resources.files(__package__).joinpath(_PACKAGE_CELLS, f"{name}.toml")
    return _parse_bytes(resource.read_bytes(), f"{name}.toml", Path.cwd())


def _parse_bytes(raw: bytes, source: str, base: Path) -> CellSpec:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(
            f"{source}: not a cell file: not UTF-8 text (byte {exc.start})", source, f"byte {exc.start}"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at (line \d+, column \d+|end of document)\)", str(exc))
        text = str(exc).replace("\n", "\\n").replace("\r", "\\r")  # "Illegal character '\n'" on one line
        raise FileFormatError(f"{source}: not valid TOML: {text}", source, m.group(1) if m else "") from None
    return parse_cell(data, source, base)


def dump_cell(spec: CellSpec) -> str:
    """``spec`` as cell-file text (TOML): ``parse_cell(tomllib.loads(dump_cell(spec))) == spec``.

    Paths (logging.out, the task's program) are written absolute; defaults of the twin's layout and of
    the coworker's script steps are left out; every other key is written.
    """
    return cell_text(spec)


# ============================================================================ parsing
def parse_cell(mapping: Any, source: str = "<cell>", base: str | Path | None = None) -> CellSpec:
    """Check a decoded cell file (``tomllib`` output) and build its :class:`CellSpec`.

    ``source`` names the file in messages; ``base`` is the folder relative paths start from
    (default: the current folder).
    """
    base = Path.cwd() if base is None else Path(base)
    if not isinstance(mapping, dict):
        raise ConfigurationError(f"{source}: a cell file is a table of tables, got {type(mapping).__name__}")
    for key in mapping:
        if key not in TABLES:
            raise ConfigurationError(
                f"{source}: [{key}]: unknown table; a cell file has " + ", ".join(f"[{t}]" for t in TABLES)
            )
    top = Reader(mapping, "", source, TABLES)
    cell = top.table("cell", ("name", "title", "summary", "duration"), required='give name = "..."')
    assert cell is not None
    name = cell.string("name")
    if not _NAME.match(name):
        cell.fail("name", "must be letters, digits, '-', '_' or '.' (it names the output folder)")
    title, summary = cell.string("title", ""), cell.string("summary", "")
    duration = cell.number("duration", 30.0, unit="s", low=0.0, low_open=True)
    robot = _robot(top)  # the tables in file order, so that the first error is the first in the file
    scanner, imus = _scanner(top), _imus(top)
    spec = CellSpec(
        name=name,
        title=title,
        summary=summary,
        duration=duration,
        robot=robot,
        scanner=scanner,
        imus=imus,
        task=_task(top, robot, base),
        controller=_controller(top),
        shield=_shield(top),
        twin=_twin(top),
        logging=_logging(top, base),
        source=source,
    )
    check_devices(spec, source)
    return spec


# ---------------------------------------------------------------------------- devices
def robot_device(text: Any, base: RobotSpec | None = None) -> RobotSpec:
    """``base`` with its device replaced by ``"twin"`` or ``"kst://HOST:PORT"`` (model and flange kept)."""
    base = RobotSpec() if base is None else base
    if text == "twin":
        return replace(base, kind="twin", host="", port=DEFAULT_PORTS["kst"])
    host, port = _device_address(text, "kst", '"twin" or an address kst://HOST:PORT')
    return replace(base, kind="kst", host=host, port=port)


def scanner_device(text: Any, base: ScannerSpec | None = None) -> ScannerSpec:
    """``base`` with its device replaced by ``"sim"`` or ``"tim://HOST:PORT"`` (model and mounting kept)."""
    base = ScannerSpec() if base is None else base
    if text == "sim":
        return replace(base, kind="sim", host="", port=DEFAULT_PORTS["tim"])
    host, port = _device_address(text, "tim", '"sim" or an address tim://HOST:PORT')
    return replace(base, kind="tim", host=host, port=port)


def imu_device(text: Any, base: ImuSpec | None = None) -> ImuSpec:
    """``base`` with its device replaced by ``"sim"`` or ``"udp://BIND:PORT"`` (mapping kept)."""
    base = ImuSpec() if base is None else base
    if text == "sim":
        return replace(base, kind="sim", bind="127.0.0.1", port=DEFAULT_PORTS["udp"])
    host, port = _device_address(text, "udp", '"sim" or an address udp://BIND:PORT')
    return replace(base, kind="udp", bind=host, port=port)


def _device_address(text: Any, scheme: str, allowed: str) -> tuple[str, int]:
    if not isinstance(text, str) or "://" not in text:
        raise ConfigurationError(f"must be {allowed}")
    if not text.startswith(f"{scheme}://"):
        raise ConfigurationError(f"must be {allowed}, not a {text.split('://', 1)[0]}:// address")
    address = parse_address(text, scheme)  # its message names the value and the accepted form
    return address.host, address.port


def with_devices(
    spec: CellSpec, *, robot: str | None = None, scanner: str | None = None, imus: str | None = None
) -> CellSpec:
    """``spec`` with the devices named (``"twin"``/``"kst://..."``, ``"sim"``/``"tim://..."``,
    ``"sim"``/``"udp://..."``) replacing its own; None keeps a device. ConfigurationError names the device."""
    changes: dict[str, Any] = {}
    if robot is not None:
        changes["robot"] = _named("robot", robot, lambda: robot_device(robot, spec.robot))
    if scanner is not None:
        changes["scanner"] = _named("scanner", scanner, lambda: scanner_device(scanner, spec.scanner))
    if imus is not None:
        changes["imus"] = _named("imus", imus, lambda: imu_device(imus, spec.imus))
    if "scanner" in changes and changes["scanner"].kind == "tim" and changes["scanner"].mounting is None:
        # a twin scenario on real devices talks to 'serve cell', whose scanner stands where the twin puts it
        changes["scanner"] = replace(changes["scanner"], mounting=twin_scanner_mounting(spec))
    out = replace(spec, **changes)
    check_devices(out, spec.source or spec.name, "with the devices given,")
    return out


def twin_scanner_mounting(spec: CellSpec) -> tuple[float, float, float, float]:
    """Where the twin of ``spec`` puts its scanner, ``(x, y, z, yaw)`` in the robot base frame [m, rad]."""
    from .twin import scanner_config

    cfg = scanner_config(spec)
    base = spec.twin.layout.robot_base()
    x, y, z = (float(cfg.position[i] - base[i]) for i in range(3))
    return (x, y, z, float(cfg.yaw))


def _named(key: str, text: str, make):
    try:
        return make()
    except ConfigurationError as exc:
        raise ConfigurationError(f"{key} device {show(text)}: {exc}") from None


def _device(reader: Reader, make, base, allowed: str):
    if not reader.has("device"):
        raise ConfigurationError(f"{reader.source}: {reader.at('device')} is missing: give {allowed}")
    try:
        return make(reader.data["device"], base)
    except ConfigurationError as exc:
        reader.fail("device", str(exc))


def _robot(top: Reader) -> RobotSpec:
    r = top.table("robot", ("device", "model", "flange"), required='give device = "twin" or "kst://HOST:PORT"')
    assert r is not None
    base = RobotSpec(
        model=r.string("model", RobotSpec.model, choices=ROBOT_MODELS),
        flange=r.string("flange", RobotSpec.flange, choices=tuple(FLANGE_HEIGHTS)),
    )
    return _device(r, robot_device, base, 'device = "twin" or "kst://HOST:PORT"')


def _scanner(top: Reader) -> ScannerSpec:
    r = top.table(
        "scanner", ("device", "model", "mounting", "stale_after"), required='give device = "sim" or "tim://HOST:PORT"'
    )
    assert r is not None
    mounting = None
    m = r.table("mounting", ("x", "y", "z", "yaw"))
    if m is not None:
        mounting = (
            m.number("x", unit="m"),
            m.number("y", unit="m"),
            m.number("z", unit="m"),
            m.number("yaw", unit="rad", low=-math.pi, high=math.pi),
        )
    base = ScannerSpec(
        model=r.string("model", ScannerSpec.model, choices=TIM_MODELS),
        mounting=mounting,
        stale_after=r.number("stale_after", ScannerSpec.stale_after, unit="s", low=0.0, low_open=True),
    )
    return _device(r, scanner_device, base, 'device = "sim" or "tim://HOST:PORT"')


def _imus(top: Reader) -> ImuSpec:
    r = top.table("imus", ("device", "mapping", "stale_after"), required='give device = "sim" or "udp://BIND:PORT"')
    assert r is not None
    mapping: dict[str, int] = {}  # none given: the thesis' ids (THESIS_SENSOR_IDS)
    m = r.table("mapping", IMU_SEGMENTS)
    if m is not None:
        for segment in IMU_SEGMENTS:
            sid = m.integer(segment)
            if not 0 <= sid <= 0xFFFF:
                m.fail(segment, "must be a sensor id in 0..65535")
            mapping[segment] = sid
        seen: dict[int, str] = {}
        for segment, sid in mapping.items():
            if sid in seen:
                m.fail(segment, f"sensor id {sid} is already worn on {seen[sid]}: each segment has its own IMU")
            seen[sid] = segment
    base = ImuSpec(
        mapping=tuple(mapping.items()),
        stale_after=r.number("stale_after", ImuSpec.stale_after, unit="s", low=0.0, low_open=True),
    )
    return _device(r, imu_device, base, 'device = "sim" or "udp://BIND:PORT"')


# ---------------------------------------------------------------------------- task
_TASK_KEYS = (
    "path",
    "hold",
    "program",
    "program_speed",
    "program_avoidance",
    "start",
    "goal_pauses",
    "reach_tolerance",
    "calibration",
    "calibration_heading",
)


def _task(top: Reader, robot: RobotSpec, base: Path) -> TaskSpec:
    t = top.table("task", _TASK_KEYS, required="give a [task.path], hold = [x, y, z] or program = FILE.json")
    assert t is not None
    given = [k for k in ("path", "hold", "program") if t.has(k)]
    if len(given) != 1:
        what = "none" if not given else " and ".join(given)
        raise ConfigurationError(
            f"{top.source}: [task] needs exactly one of path ([task.path]), hold, program; got {what}"
        )
    for key in ("program_speed", "program_avoidance"):
        if t.has(key) and not t.has("program"):
            t.fail(key, "applies to a task given as program = FILE.json only")
    path, hold, program = None, None, ""
    if t.has("path"):
        path = _path(t)
    elif t.has("hold"):
        hold = _hold(t, robot)
    else:
        program = _resolve(t.string("program"), base)
        points = _program_points(t, program, robot)
        speed = t.number("program_speed", 0.1, unit="m/s", low=0.0, low_open=True)
        avoidance = t.boolean("program_avoidance", True)
        path = TaskPath.from_points(points, speed=speed, avoidance=[avoidance] * (len(points) - 1))
    return TaskSpec(
        path=path,
        hold_point=hold,
        goal_pauses=t.boolean("goal_pauses", TaskSpec.goal_pauses),
        reach_tolerance=t.number("reach_tolerance", TaskSpec.reach_tolerance, unit="m", low=0.0, low_open=True),
        calibration=t.number("calibration", TaskSpec.calibration, unit="s", low=0.0, low_open=True),
        calibration_heading=t.number("calibration_heading", None, unit="rad", low=-2 * math.pi, high=2 * math.pi),
        start=t.vector("start", 3, None, unit="m", what="x, y, z in the robot base frame"),
        program=program,
    )


def _path(t: Reader) -> TaskPath:
    p = t.table("path", ("start", "speed", "segments"))
    assert p is not None
    start = p.vector("start", 3, unit="m", what="x, y, z in the robot base frame")
    speed = p.number("speed", 0.1, unit="m/s", low=0.0, low_open=True)
    segs = p.tables("segments", ("to", "speed", "avoidance", "name"), what="to, speed, avoidance, name")
    if not segs:
        p.fail("segments", "a path needs at least one segment: segments = [{ to = [x, y, z] }, ...]")
    points, speeds, flags, names = [start], [], [], []
    for s in segs:
        to = s.vector("to", 3, unit="m", what="x, y, z in the robot base frame")
        if math.dist(to, points[-1]) < 1e-9:
            s.fail("to", f"has no length: it ends where it starts ({show(list(points[-1]))})")
        points.append(to)
        speeds.append(s.number("speed", None, unit="m/s", low=0.0, low_open=True))
        flags.append(s.boolean("avoidance", True))
        names.append(s.string("name", ""))
    return TaskPath(
        [Segment(points[i], points[i + 1], speeds[i], flags[i], names[i]) for i in range(len(segs))], speed=speed
    )


def _hold(t: Reader, robot: RobotSpec) -> tuple[float, float, float]:
    value = t.data["hold"]
    if value == "home":  # the TCP at the robot's home pose (robots.HOME)
        from .. import kinematics, robots

        model = robot_model(robot)
        p = kinematics.tcp_pose(model, robots.HOME)[:3, 3]
        return (float(p[0]), float(p[1]), float(p[2]))
    if isinstance(value, str):
        t.fail("hold", 'must be "home" or an array of 3 numbers (x, y, z in the robot base frame) [m]')
    return t.vector("hold", 3, unit="m", what="x, y, z in the robot base frame")


def _finite_number(x: Any) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


def _resolve(text: str, base: Path) -> str:
    p = Path(text).expanduser()
    return str((p if p.is_absolute() else base / p).resolve())


def _program_points(t: Reader, path: str, robot: RobotSpec) -> list[tuple[float, float, float]]:
    """The TCP positions of a taught program's move steps, consecutive repeats dropped.

    The program file is the HMI's (``safecobot view teach``; :mod:`safecobot.control.program`,
    docs/hmi.md), read and checked by :func:`~safecobot.control.program.load_program`. Gripper steps
    are skipped (the cell's loop has no gripper) and orientations are not used: the loop steers the
    TCP position (the avoidance controller is 3-D).
    """
    if not Path(path).is_file():
        t.fail("program", f"no such file ({path})")
    program = load_program(path)
    if program.robot and program.robot != robot.model:
        t.fail("program", f"was taught on {program.robot!r}, the cell's robot is {robot.model!r}")
    points: list[tuple[float, float, float]] = []
    for step in program.moves:
        p = (float(step.position[0]), float(step.position[1]), float(step.position[2]))
        if not points or math.dist(p, points[-1]) >= 1e-6:
            points.append(p)
    if len(points) < 2:
        t.fail("program", f"needs at least two move steps at different positions, {path} has {len(points)}")
    return points


# ---------------------------------------------------------------------------- controller
def _controller(top: Reader) -> ControllerSpec:
    raw = top.data.get("controller")
    if raw is None:
        return ControllerSpec()
    kind = Reader(raw, "[controller]", top.source, tuple(raw) if isinstance(raw, dict) else ("kind",)).string(
        "kind", "avoidance", choices=CONTROLLERS
    )
    cls = CONTROLLER_SETTINGS[kind]
    names = tuple(f.name for f in fields(cls) if f.name not in _NOT_SETTABLE)
    c = Reader(raw, "[controller]", top.source, ("kind", *names, *_NOT_SETTABLE))
    for key in _NOT_SETTABLE:
        if c.has(key):
            c.fail(key, "the control period is the loop's cycle (the twin's timestep, a real robot's round trip)")
    params = {k: c.number(k) for k in names if c.has(k)}
    _settings(c, cls, params)
    return ControllerSpec(kind=kind, params=tuple(sorted(params.items())))


def _settings(reader: Reader, cls: type, values: dict[str, Any]) -> Any:
    """``cls(**values)``, its ConfigurationError blamed on the one key that causes it alone, or on the table."""
    try:
        return cls(**values)
    except ConfigurationError as exc:
        for key, value in values.items():
            try:
                cls(**{key: value})
            except ConfigurationError as alone:
                reader.fail(key, str(alone))
        raise ConfigurationError(f"{reader.source}: {reader.where}: {exc}") from None


def _shield(top: Reader) -> ShieldSpec:
    names = tuple(f.name for f in fields(OccupancyConfig))
    sh = top.table("shield", ("mode", *names))
    if sh is None:
        return ShieldSpec()
    mode = sh.string("mode", ShieldSpec.mode, choices=SHIELD_MODES)
    params = {k: sh.number(k) for k in names if sh.has(k)}
    _settings(sh, OccupancyConfig, params)
    return ShieldSpec(mode=mode, params=tuple(sorted(params.items())))


# ---------------------------------------------------------------------------- the twin's world
_LAYOUT_VECTORS = {"table_half": "half sizes x, y, z", "base_pos": "x, y, z in the world frame"}


def _twin(top: Reader) -> TwinSpec:
    tw = top.table("twin", ("layout", "fixtures", "coworker"))
    if tw is None:
        return TwinSpec()
    return TwinSpec(layout=_layout(tw), fixtures=_fixtures(tw), coworker=_coworker(tw))


def _layout(tw: Reader) -> CellLayout:
    names = tuple(f.name for f in fields(CellLayout))
    lay = tw.table("layout", names)
    if lay is None:
        return CellLayout()
    values: dict[str, Any] = {}
    for f in fields(CellLayout):
        if not lay.has(f.name) or f.name == "obstacles":
            continue
        default = f.default
        if f.name in _LAYOUT_VECTORS:
            values[f.name] = lay.vector(f.name, 3, unit="m", what=_LAYOUT_VECTORS[f.name])
        elif isinstance(default, bool):
            values[f.name] = lay.boolean(f.name)
        else:
            values[f.name] = lay.number(f.name)
    boxes = []
    for b in lay.tables("obstacles", ("pos", "half", "name"), what="pos, half, name"):
        pos = b.vector("pos", 3, unit="m", what="centre x, y, z in the world frame")
        half = b.vector("half", 3, unit="m", what="half sizes x, y, z")
        for i, h in enumerate(half):
            if h <= 0:
                b.fail("half", f"half sizes must be > 0 m, item [{i}] is {h:g}")
        boxes.append(Box(pos, half, b.string("name", "box")))
    values["obstacles"] = tuple(boxes)
    return _settings(lay, CellLayout, values)


def _fixtures(tw: Reader) -> np.ndarray | None:
    rows = []
    for f in tw.tables("fixtures", ("start", "end", "radius"), what="start, end, radius"):
        start = f.vector("start", 3, unit="m", what="x, y, z in the robot base frame")
        end = f.vector("end", 3, unit="m", what="x, y, z in the robot base frame")
        rows.append([*start, *end, f.number("radius", unit="m", low=0.0, low_open=True)])
    return np.array(rows, dtype=float) if rows else None


def _coworker(tw: Reader) -> CoworkerSpec:
    c = tw.table("coworker", ("start", "percentile", "sex", "script"))
    if c is None:
        return CoworkerSpec()
    start = c.vector("start", 3, CoworkerSpec.start, unit="m, m, rad", what="x, y, heading in the world frame")
    if c.has("start") and not -2 * math.pi <= start[2] <= 2 * math.pi:
        c.fail("start", "the heading (item [2]) must lie in [-2 pi, 2 pi] rad")
    percentile = c.integer("percentile", CoworkerSpec.percentile, choices=(5, 50, 95))
    sex = c.string("sex", CoworkerSpec.sex, choices=("male", "female"))
    steps = c.tables("script", _ALL_STEP_KEYS, what="kind = walk, stand, reach, hold_forearm_out or lower_arm")
    if not steps:
        c.fail("script", 'the coworker needs a script of at least one step, e.g. [{ kind = "stand", duration = 30 }]')
    script = tuple(_script_step(s) for s in steps)
    dims = body_dimensions(percentile, sex)
    try:
        Coworker(dims, script, start=start)
    except (ConfigurationError, UnreachablePoseError, InputError):
        for i in range(len(script)):  # the first step the coworker cannot do, e.g. a reach out of reach
            try:
                Coworker(dims, script[: i + 1], start=start)
            except (ConfigurationError, UnreachablePoseError, InputError) as exc:
                where = f"{c.at('script')}[{i}]"
                raise ConfigurationError(f"{c.source}: {where} = {show(c.data['script'][i])}: {exc}") from None
        raise
    return CoworkerSpec(start=start, script=script, percentile=percentile, sex=sex)


_STEP_KEYS = {
    "walk": ("waypoints", "speed", "step_length", "turn_time"),
    "stand": ("duration", "yaw", "turn_time"),
    "reach": ("side", "target", "duration", "move_time"),
    "hold_forearm_out": ("side", "duration", "azimuth", "move_time"),
    "lower_arm": ("side", "duration", "move_time"),
}


_ALL_STEP_KEYS = ("kind", *dict.fromkeys(k for keys in _STEP_KEYS.values() for k in keys))


def _script_step(s: Reader):
    kind = s.string("kind", choices=tuple(_STEP_KEYS))
    for key in s.data:
        if key != "kind" and key not in _STEP_KEYS[kind]:
            s.fail(key, f"unknown key for a {kind} step; it takes {', '.join(_STEP_KEYS[kind])}")
    defaults = {f.name: f.default for f in fields(SCRIPT_KINDS[kind])}
    values: dict[str, Any] = {}
    for key in _STEP_KEYS[kind]:
        d = defaults[key]
        if key == "waypoints":
            wps = s.array("waypoints", what="an array of [x, y] points [m, world frame]")
            if not wps:
                s.fail("waypoints", "a walk needs at least one [x, y] waypoint")
            values[key] = tuple(
                s.vector_of(key, w, 2, "an array of 2 numbers (x, y in the world frame) [m]", f"[{i}]")
                for i, w in enumerate(wps)
            )
        elif key == "target":
            values[key] = s.vector("target", 3, unit="m", what="x, y, z in the world frame")
        elif key == "side":
            values[key] = s.string("side", choices=("left", "right"))
        elif key == "yaw":
            values[key] = s.number("yaw", None, unit="rad", low=-2 * math.pi, high=2 * math.pi)
        elif key == "azimuth":
            values[key] = s.number("azimuth", d, unit="rad", low=-math.pi / 2, high=math.pi / 2)
        elif key in ("turn_time",):
            values[key] = s.number(key, d, unit="s", low=0.0)
        else:  # duration, move_time, speed, step_length: > 0
            unit = {"speed": "m/s", "step_length": "m"}.get(key, "s")
            values[key] = s.number(key, REQUIRED if d is dataclasses.MISSING else d, unit=unit, low=0.0, low_open=True)
    return SCRIPT_KINDS[kind](**values)


# ---------------------------------------------------------------------------- logging
def _logging(top: Reader, base: Path) -> LogSpec:
    lg = top.table("logging", ("out", "snapshots"))
    if lg is None:
        return LogSpec()
    out = lg.string("out", None)
    if out is not None and not out.strip():
        lg.fail("out", "must name a folder")
    return LogSpec(
        out=None if out is None else Path(_resolve(out, base)),
        snapshots=lg.boolean("snapshots", LogSpec.snapshots),
    )


# ============================================================================ summary
def describe_cell(spec: CellSpec) -> str:
    """One paragraph on the cell: devices, task (length, goal time), controller, duration, the twin's world."""
    r, s, m = spec.robot, spec.scanner, spec.imus
    robot = f"{r.model} with {r.flange}, " + ("in the twin" if r.kind == "twin" else f"KST server at {r.host}:{r.port}")
    mount = (
        "at the twin's table corner"
        if s.mounting is None
        else "at x {:.3f} m, y {:.3f} m, z {:.3f} m, yaw {:.3f} rad (base frame)".format(*s.mounting)
    )
    scanner = f"{s.model} " + ("simulated" if s.kind == "sim" else f"at {s.host}:{s.port}") + f" {mount}"
    ids = ", ".join(f"{k} {v}" for k, v in (m.mapping or THESIS_SENSOR_IDS.items()))
    imus = f"{len(IMU_SEGMENTS)} IMUs " + ("simulated" if m.kind == "sim" else f"streaming to {m.bind}:{m.port}")
    imus += "" if m.kind == "sim" else f" (sensor ids {ids})"
    task = spec.task
    if task.path is not None:
        p = task.path
        goal_s = sum(sg.length / p.speed_of(i) for i, sg in enumerate(p.segments))
        speeds = [p.speed_of(i) for i in range(len(p))]
        on = sum(sg.avoidance for sg in p.segments)
        what = (
            f"a path of {len(p)} segment{'s' * (len(p) != 1)}, {p.length:.3f} m at "
            + (f"{speeds[0]:g} m/s" if len(set(speeds)) == 1 else f"{min(speeds):g}-{max(speeds):g} m/s")
            + f" ({goal_s:.1f} s of goal motion), avoidance on {on} of {len(p)}"
        )
        if task.program:
            what += f", from the taught program {task.program}"
        what += "; the goal pauses while the coworker is in the safety zone" if task.goal_pauses else ""
    else:
        hp = [round(float(x), 3) + 0.0 for x in (task.hold_point or (0.0, 0.0, 0.0))]
        what = "hold the TCP at ({:.3f}, {:.3f}, {:.3f}) m, base frame".format(*hp)
    params = ", ".join(f"{k} = {v:g}" for k, v in spec.controller.params) or "default settings"
    names = {"ssm": "speed and separation monitoring", "pfl": "power and force limiting"}
    shield = "off"
    if spec.shield.mode != "off":
        settings = "".join(f", {k} = {v:g}" for k, v in spec.shield.params)
        shield = f"{spec.shield.mode} ({names.get(spec.shield.mode, spec.shield.mode)}{settings})"
    tw = spec.twin
    twin = ""
    if spec.robot.kind == "twin" or spec.scanner.kind == "sim" or spec.imus.kind == "sim":
        cw = tw.coworker
        n_fix = 0 if tw.fixtures is None else len(tw.fixtures)
        twin = (
            f" The twin: {len(tw.layout.obstacles)} obstacle box{'es' * (len(tw.layout.obstacles) != 1)}, "
            f"{n_fix} fixed capsule{'s' * (n_fix != 1)}, a P{cw.percentile} {cw.sex} coworker with "
            f"{len(cw.script)} script steps."
        )
    return (
        f"{spec.name}" + (f" ({spec.title})" if spec.title else "") + f": robot {robot}; scanner {scanner}; {imus}. "
        f"Task: {what}; calibration {task.calibration:g} s. Controller: {spec.controller.kind} ({params}). "
        f"Shield: {shield}. Runs {spec.duration:.1f} s." + twin
    )


__all__ = [
    "CONTROLLER_SETTINGS",
    "DEFAULT_PORTS",
    "IMU_SEGMENTS",
    "SCRIPT_KINDS",
    "TABLES",
    "describe_cell",
    "dump_cell",
    "imu_device",
    "load_cell_file",
    "packaged",
    "packaged_names",
    "parse_cell",
    "robot_device",
    "scanner_device",
    "twin_scanner_mounting",
    "with_devices",
]
