"""The ``safecobot`` command line: ``run``, ``cell``, ``bench``, ``demo``, ``serve tim|kst|cell``, ``view``
(docs/cli.md).

Exit codes: 0 done, 2 bad input (an option, a file, a port in use, a device that does not answer:
one line on stderr naming what was wrong, no traceback), 1 a bug (its traceback), 130 interrupted.

Start-up is kept short: this module imports the standard library, :mod:`safecobot.errors` and the
static tables of scenarios and suites only; parsing (argparse) and checking every value happen before
anything heavy (rich, numpy, Numba, MuJoCo, viser) is imported, so ``--help`` and argument errors
answer at once. (typer, the first choice, costs 0.6 s here before the first line: it imports
pydantic for every typed option and rich's markdown for the help.)
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from ..errors import (
    ConfigurationError,
    DeviceConnectionError,
    DeviceTimeoutError,
    FileFormatError,
    InputError,
    ModelError,
)
from . import _cli_values as v
from .bench import SUITES
from .bench import SUMMARIES as SUITE_SUMMARIES
from .scenarios import LIVE, OPTIONS, SCENARIOS, SCENES
from .scenarios import SUMMARIES as SCENARIO_SUMMARIES

if TYPE_CHECKING:
    from rich.console import Console

#: Errors that mean bad input, not a bug: reported in one line with exit code 2. ``OSError`` covers
#: files (missing, unreadable) and sockets (a port in use), and with it ``DeviceConnectionError``
#: and ``DeviceTimeoutError`` (a device that refuses or does not answer).
BAD_INPUT = (
    ConfigurationError,
    FileFormatError,
    InputError,
    ModelError,
    DeviceConnectionError,
    DeviceTimeoutError,
    OSError,
)
EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

#: The robots of ``--robot`` and the media flanges of ``serve kst --flange`` (``robots.iiwa``'s names).
ROBOTS = ("iiwa14", "iiwa7")
FLANGES = (
    "none",
    "media_flange_electric",
    "media_flange_pneumatic",
    "media_flange_io_pneumatic",
    "media_flange_touch_pneumatic",
    "medien_flansch_elektrisch",
    "medien_flansch_pneumatisch",
    "medien_flansch_io_pneumatisch",
    "medien_flansch_touch_pneumatisch",
)
IMPEDANCE_STOP = ("auto", "faithful", "lenient")
#: Speed of the coworker in the avoidance scenarios [m/s] (a slow stroll to a brisk walk).
HUMAN_SPEED = (0.05, 2.0)
#: ``view --speed``: multiple of real time (0 = as fast as possible).
VIEW_SPEED = (0.0, 100.0)
#: ``view --kst-timeout`` [s].
KST_TIMEOUT = (0.0, 600.0)
ALL_SCENES = tuple(dict.fromkeys(s for scenes in SCENES.values() for s in scenes))


# ------------------------------------------------------------------------------------------- parser
class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the tables of the descriptions as written; wider help column."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=30, width=100)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line: ``safecobot run: --seed must be ..., got '-1'``."""

    def error(self, message: str) -> NoReturn:
        m = re.match(r"argument (\S+?)(?:/\S+)?: (.*)$", message)
        if m:  # "--seed must be ..." reads as a sentence; other messages follow a colon
            name, text = m.groups()
            verb = text.split(" ", 1)[0]
            message = f"{name} {text}" if verb in ("must", "is", "has", "cannot", "expected") else f"{name}: {text}"
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message} (see '{self.prog} --help')\n")


def _table(rows: dict[str, str], indent: int = 2) -> str:
    width = max(len(k) for k in rows)
    return "\n".join(f"{' ' * indent}{k:<{width}}  {s}" for k, s in rows.items())


def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="run a thesis experiment on the twin (metrics.json, report.html, figures)",
        description="Run a scenario on the twin; writes metrics.json, report.html (every metric explained),\n"
        "its figures and recordings into --out, and prints their paths.\n\nscenarios:\n" + _table(SCENARIO_SUMMARIES),
        epilog="The scenario decides its simulated duration and the coworker's speed unless told.\n"
        "--human-speed applies to avoid-arm, avoid-approach, assembly and newton-iiwa; --scene to newton-planar;\n"
        "--duration to all but newton-planar. --robot, --scanner and --imus run the cell scenarios ("
        + ", ".join(LIVE)
        + ")\non real devices, or on 'safecobot serve cell' (docs/cell.md). Exit codes: 0 done, 2 bad input, 1 a bug.",
        formatter_class=_Formatter,
    )
    p.add_argument("scenario", metavar="SCENARIO", type=v.choice(*SCENARIOS), help="the scenario (see the list above)")
    p.add_argument(
        "--out", metavar="DIR", type=v.output_folder, help="output folder [default: out/SCENARIO]", default=None
    )
    p.add_argument(
        "--seed", metavar="N", type=v.seed, default=0, help=f"seed of every random choice, 0..{v.SEED_MAX} [default: 0]"
    )
    p.add_argument(
        "--duration", metavar="S", type=v.duration, help="simulated duration [s], > 0 [default: the scenario's]"
    )
    p.add_argument(
        "--human-speed",
        metavar="M/S",
        type=v.in_range(*HUMAN_SPEED, "m/s", what="a speed"),
        help=f"coworker's walking speed [m/s], {HUMAN_SPEED[0]:g}..{HUMAN_SPEED[1]:g} (avoidance scenarios)",
    )
    p.add_argument(
        "--scene",
        metavar="NAME",
        type=v.choice(*ALL_SCENES),
        help="scene variant (newton-planar: cluttered-start, the default, or open)",
    )
    _device_options(p)
    p.set_defaults(handler=_run)


#: The device options of ``run`` and ``cell``: option -> (address form, what it replaces).
DEVICE_OPTIONS = {
    "robot": ("kst://HOST:PORT", "the robot: a KST server (the iiwa's MatlabToolboxServer), or 'twin'"),
    "scanner": ("tim://HOST:PORT", "the laser scanner: a SICK TiM5xx, or 'sim'"),
    "imus": ("udp://BIND:PORT", "the IMUs: the IMU stream received on BIND:PORT, or 'sim'"),
}


def _device_options(p) -> None:
    for option, (form, what) in DEVICE_OPTIONS.items():
        p.add_argument(f"--{option}", metavar="ADDR", help=f"{what}: {form} [default: the cell's]")
    p.add_argument(
        "--shield",
        metavar="MODE",
        type=v.choice("off", "ssm", "pfl"),
        help="the safety shield around every command: off, ssm (speed and separation monitoring against the "
        "coworker's reachable occupancy), or pfl (ssm, and where separation cannot be kept motion only below "
        "ISO/TS 15066 transient contact speeds; docs/safety.md) [default: the cell's]",
    )


def _add_cell(sub) -> None:
    p = sub.add_parser(
        "cell",
        help="check or run a cell file (TOML): devices, task, controller, the twin's world",
        description="A cell file describes a whole cell in TOML: the robot (the twin or a KST server), the laser\n"
        "scanner and the IMUs (simulated or real, by address), the task (a path, a hold point or a taught\n"
        "program), the controller and its settings, the twin's world and logging (docs/cell.md).\n"
        "CELL is a file or the name of a packaged cell: " + ", ".join(v.packaged_cells()) + ".",
        formatter_class=_Formatter,
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", parser_class=_Parser)
    actions.required = True
    cell_help = "a cell file (TOML) or the name of a packaged cell"
    check = actions.add_parser(
        "check",
        help="check a cell file and describe the cell in one paragraph",
        description="Check every table and key of a cell file (one line naming the key and value on an error,\n"
        "exit code 2) and describe the cell: devices, task length and duration, controller. Starts nothing.",
        formatter_class=_Formatter,
    )
    check.add_argument("cell", metavar="CELL", type=v.cell_file, help=cell_help)
    _device_options(check)
    check.set_defaults(handler=_cell_check)
    run = actions.add_parser(
        "run",
        help="run a cell: the closed loop for its duration (metrics.json, report.html, cycles.npz)",
        description="Run the cell for its duration: on the twin (all devices simulated) or on real devices\n"
        "(all three by address, e.g. those of 'safecobot serve cell'). Writes metrics.json, report.html and\n"
        "cycles.npz into --out.",
        epilog="Exit codes: 0 done, 2 bad input (a bad cell file, a device that does not answer), 1 a bug.",
        formatter_class=_Formatter,
    )
    run.add_argument("cell", metavar="CELL", type=v.cell_file, help=cell_help)
    run.add_argument(
        "--out",
        metavar="DIR",
        type=v.output_folder,
        help="output folder [default: the cell's logging.out, else out/NAME]",
    )
    run.add_argument(
        "--seed", metavar="N", type=v.seed, default=0, help=f"seed of every random choice, 0..{v.SEED_MAX} [default: 0]"
    )
    run.add_argument("--duration", metavar="S", type=v.duration, help="duration [s], > 0 [default: the cell's]")
    _device_options(run)
    run.set_defaults(handler=_cell_run)


def _add_bench(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time a benchmark suite side by side against its baselines",
        description="Run a benchmark suite side by side against its baselines in one process.\n\n"
        "Results go to --out (default out/bench): benchmarks.md (the suite's section), SUITE.json\n"
        "and the figures. Only --record updates the record, docs/benchmarks.md and docs/img/\n"
        "(full runs only: never with --quick).\n\nsuites:\n" + _table(SUITE_SUMMARIES),
        formatter_class=_Formatter,
    )
    p.add_argument("suite", metavar="SUITE", type=v.choice(*SUITES), help="the suite (see the list above)")
    p.add_argument("--quick", action="store_true", help="fewer sizes and rounds: a smoke run, never for the record")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=v.output_folder,
        default=Path("out/bench"),
        help="folder of benchmarks.md, SUITE.json and the figures [default: out/bench]",
    )
    p.add_argument(
        "--record",
        action="store_true",
        help="also write the suite's section of docs/benchmarks.md and its figures into docs/img/ "
        "(run from the repository root)",
    )
    p.set_defaults(handler=_bench)


def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="iiwa 14 kinematics and dynamics along a motion, with figures",
        description="A short showcase: RNEA torques, gravity share, kinetic energy and IK accuracy of an\n"
        "iiwa 14 along a joint motion; writes metrics.json, report.html and figures into --out.",
        formatter_class=_Formatter,
    )
    p.add_argument(
        "--out", metavar="DIR", type=v.output_folder, default=Path("out/demo"), help="output folder [default: out/demo]"
    )
    p.set_defaults(handler=_demo)


def _server_options(p, default_port: int, what: str, host_note: str = "loopback unless told otherwise") -> None:
    """--host and --port of every command that listens (one behaviour: a busy port is refused, 0 = any)."""
    p.add_argument(
        "--host",
        metavar="ADDRESS",
        type=v.host,
        default="127.0.0.1",
        help=f"IP address to listen on ({host_note}) [default: 127.0.0.1]",
    )
    p.add_argument(
        "--port",
        metavar="PORT",
        type=v.port,
        default=default_port,
        help=f"TCP port{what}, 0..65535; 0 = any free port (printed) [default: {default_port}]",
    )


def _add_serve(sub) -> None:
    p = sub.add_parser(
        "serve",
        help="run a simulated device on TCP, fed by the twin",
        description="Run a simulated device on TCP, fed by the twin, until --duration or Ctrl-C.\n\n"
        "devices:\n"
        + _table(
            {
                "tim": "the twin cell's laser scanner as a SICK TiM5xx (CoLa A/B, 15 Hz)",
                "kst": "the twin's iiwa as a KUKA Sunrise Toolbox server (KST protocol, 1 kHz)",
                "cell": "a scenario's whole twin cell at once: KST robot, TiM scanner and IMU stream",
            }
        )
        + "\n\nA port in use is refused (exit code 2); --port 0 picks a free one and the banner prints it.",
        formatter_class=_Formatter,
    )
    devices = p.add_subparsers(dest="device", metavar="DEVICE", parser_class=_Parser)
    devices.required = True
    tim = devices.add_parser(
        "tim",
        help="the twin cell's laser scanner as a simulated SICK TiM5xx",
        description="Serve the twin cell's laser scanner as a simulated SICK TiM5xx (CoLa A and B, 15 Hz,\n"
        "real time): the cell of 'safecobot run idle-cell'. Any TiM5xx client can connect.",
        formatter_class=_Formatter,
    )
    _server_options(tim, 2112, " (2112 on the real TiM5xx)")
    tim.add_argument(
        "--beams",
        metavar="N",
        type=v.int_choice(811, 271),
        default=811,
        help="beams per scan: 811 (TiM561/571, 0.333 deg) or 271 (TiM551, 1 deg) [default: 811]",
    )
    tim.add_argument(
        "--seed",
        metavar="N",
        type=v.seed,
        default=0,
        help=f"seed of the coworker's sway and the range noise, 0..{v.SEED_MAX} [default: 0]",
    )
    tim.add_argument(
        "--duration", metavar="S", type=v.duration, help="stop after this many wall seconds [s] [default: Ctrl-C]"
    )
    tim.set_defaults(handler=_serve_tim)
    kst = devices.add_parser(
        "kst",
        help="the twin's iiwa as a simulated KUKA Sunrise Toolbox server",
        description="Serve the twin's iiwa as a simulated KUKA Sunrise Toolbox (KST) server, real time,\n"
        "for KstClient, iiwaPy3 or the MATLAB KST class.",
        formatter_class=_Formatter,
    )
    _server_options(kst, 30001, " (30001 on the real KST server)")
    kst.add_argument(
        "--robot", metavar="NAME", type=v.choice(*ROBOTS), default="iiwa14", help="iiwa14 or iiwa7 [default: iiwa14]"
    )
    kst.add_argument(
        "--flange",
        metavar="NAME",
        type=v.choice(*FLANGES),
        default="none",
        help="media flange: " + ", ".join(FLANGES[:5]) + " [default: none]",
    )
    kst.add_argument(
        "--impedance-stop",
        metavar="MODE",
        type=v.choice(*IMPEDANCE_STOP),
        default="auto",
        help="replies to an impedance stop: auto, faithful (2 'done') or lenient (1) [default: auto]",
    )
    kst.add_argument(
        "--duration", metavar="S", type=v.duration, help="stop after this many wall seconds [s] [default: Ctrl-C]"
    )
    kst.set_defaults(handler=_serve_kst)
    _add_serve_cell(devices)


def _add_view(sub) -> None:
    p = sub.add_parser(
        "view",
        help="the web HMI: teach mode, a replay, or a live scenario in the browser",
        description="Serve the web HMI: a 3-D view of the cell in the browser.\n\ntargets:\n"
        + _table(
            {
                "teach": "teach mode on the twin (default), or with --kst on a real iiwa",
                "FILE.npz": "replay of a recording (e.g. out/idle-cell/recording.npz) with a time slider",
                **{name: f"live view of 'safecobot run {name}' while it runs" for name in LIVE},
            }
        )
        + "\n\nThe page is no enabling device and no emergency stop: on a real robot keep the robot's\n"
        "own (docs/hmi.md). A port in use is refused (exit code 2); --port 0 picks a free one (printed).",
        formatter_class=_Formatter,
    )
    p.add_argument("target", metavar="TARGET", nargs="?", default="teach", help="teach, FILE.npz or a live scenario")
    _server_options(p, 8080, " of the page", host_note="the page can move the robot: keep loopback")
    p.add_argument(
        "--robot",
        metavar="NAME",
        type=v.choice(*ROBOTS),
        default="iiwa14",
        help="iiwa14 or iiwa7: teach mode and replays; with --kst the robot behind the server [default: iiwa14]",
    )
    p.add_argument(
        "--kst",
        metavar="HOST[:PORT]",
        type=v.kst_address,
        help="teach mode on a real iiwa: its KST server (MatlabToolboxServer; port 30001 unless given), "
        "e.g. 172.31.1.147; jog is off there: push the handle",
    )
    p.add_argument(
        "--kst-timeout",
        metavar="S",
        type=v.in_range(KST_TIMEOUT[0], KST_TIMEOUT[1], "s", low_open=True, what="a timeout"),
        help="with --kst: timeout of the connect and of every request [s], (0, 600] [default: 3]",
    )
    p.add_argument(
        "--program",
        metavar="FILE",
        type=v.file_to_load_or_write,
        help="teach mode: program file (JSON), loaded if it exists; Save program writes it [default: OUT/program.json]",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        type=v.output_folder,
        help="folder for recordings, reports and programs [default: out/teach, out/view-SCENARIO]",
    )
    p.add_argument("--seed", metavar="N", type=v.seed, help=f"live scenario: seed, 0..{v.SEED_MAX} [default: 0]")
    p.add_argument(
        "--duration",
        metavar="S",
        type=v.duration,
        help="live scenario: simulated duration [s] [default: the scenario's]",
    )
    p.add_argument(
        "--speed",
        metavar="X",
        type=v.in_range(*VIEW_SPEED, "x real time", what="a multiple of real time"),
        help=f"live scenario: x real time, {VIEW_SPEED[0]:g}..{VIEW_SPEED[1]:g}; 0 = as fast as possible [default: 1]",
    )
    p.add_argument("--fast", action="store_true", help="teach mode on the twin: run it as fast as the CPU allows")
    p.add_argument(
        "--serve-for", metavar="S", type=v.duration, help="stop after this many wall seconds [s] [default: Ctrl-C]"
    )
    p.set_defaults(handler=_view)


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command (cheap: no module beyond the standard library is imported)."""
    parser = _Parser(
        prog="safecobot",
        description="safecobot: safe human-robot collaboration toolkit (KUKA iiwa, digital twin, thesis "
        "experiments).\nSee 'safecobot COMMAND --help' and docs/cli.md.",
        epilog="Exit codes: 0 done, 2 bad input (one line on stderr), 1 a bug (with its traceback).",
        formatter_class=_Formatter,
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"safecobot {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for add in (_add_run, _add_cell, _add_bench, _add_demo, _add_serve, _add_view):
        add(sub)
    return parser


# ------------------------------------------------------------------------------------------- commands
def _console() -> Console:
    from rich.console import Console

    return Console()


def _refuse(option: str, message: str) -> NoReturn:
    raise ConfigurationError(f"{option} {message}")


def _run(args: argparse.Namespace) -> int:
    name = args.scenario
    takes = OPTIONS[name]
    extra: dict[str, Any] = {}
    for option, key in (("--duration", "duration"), ("--human-speed", "human_speed"), ("--scene", "scene")):
        value = getattr(args, key)
        if value is None:
            continue
        if key not in takes:
            _refuse(option, f"does not apply to {name!r}")
        if key == "scene" and value not in SCENES[name]:
            _refuse(option, f"must be one of {', '.join(SCENES[name])} for {name!r}; got {value!r}")
        extra[key] = value
    if "duration" in takes:
        extra.setdefault("duration", None)
    devices = {k: getattr(args, k) for k in DEVICE_OPTIONS if getattr(args, k) is not None}
    if devices and name not in LIVE:
        _refuse(f"--{next(iter(devices))}", f"does not apply to {name!r}: the cell scenarios ({', '.join(LIVE)}) do")
    if args.shield is not None and name not in LIVE:
        _refuse("--shield", f"does not apply to {name!r}: the cell scenarios ({', '.join(LIVE)}) do")
    out = Path("out") / name if args.out is None else args.out
    console = _console()
    from ._progress import phase, report_outputs, written_since

    start = time.time()
    with phase(console, f"loading {name} (imports numpy, Numba, MuJoCo)"):
        module = importlib.import_module(SCENARIOS[name])
    if devices or args.shield is not None:  # the scenario's cell on other devices, or with another shield
        spec = module.task(extra.get("duration"), extra.get("human_speed"), args.seed)
        spec = _with_shield(_cell_with_devices(spec, devices), args.shield)
        _run_cell_spec(spec, out, args.seed, console)
    else:
        module.run(out=out, seed=args.seed, console=console, **extra)
    report_outputs(console, written_since(out, start), f"{name}: outputs")
    return EXIT_OK


# ------------------------------------------------------------------------------------------- cell files
def _cell_with_devices(spec, devices: dict[str, str]):
    """``spec`` with the devices of ``--robot/--scanner/--imus`` (each address checked, named by its option)."""
    from ..cell import files

    for key, make in (("robot", files.robot_device), ("scanner", files.scanner_device), ("imus", files.imu_device)):
        if key in devices:
            try:
                make(devices[key])
            except ConfigurationError as exc:
                _refuse(f"--{key} {devices[key]}", str(exc))
    return files.with_devices(spec, **devices) if devices else spec


def _with_shield(spec, mode: str | None):
    """``spec`` with the shield of ``--shield`` (None: the cell's own)."""
    from dataclasses import replace

    return spec if mode is None else replace(spec, shield=replace(spec.shield, mode=mode))


def _load_cell(args: argparse.Namespace):
    """The cell of ``CELL`` (a file, or a packaged cell by name) with the device options applied."""
    from ..cell import files

    text = args.cell
    spec = (
        files.packaged(text) if text in v.packaged_cells() and not Path(text).exists() else files.load_cell_file(text)
    )
    devices = {k: getattr(args, k) for k in DEVICE_OPTIONS if getattr(args, k) is not None}
    return _with_shield(_cell_with_devices(spec, devices), args.shield)


def _run_cell_spec(spec, out: Path, seed: int, console: Console) -> dict:
    """The cell runner of the scenarios (:func:`~safecobot.apps.scenarios._avoidance_cell.run_cell`)."""
    from .scenarios._avoidance_cell import run_cell

    return run_cell(spec, out, seed, console)


def _cell_check(args: argparse.Namespace) -> int:
    import textwrap

    from ..cell.files import describe_cell

    spec = _load_cell(args)
    print(f"{args.cell}: a valid cell file.")
    print(textwrap.fill(describe_cell(spec), width=100))
    return EXIT_OK


def _cell_run(args: argparse.Namespace) -> int:
    console = _console()
    from dataclasses import replace

    from ._progress import phase, report_outputs, written_since

    with phase(console, f"loading the cell {args.cell} (imports numpy, Numba, MuJoCo)"):
        spec = _load_cell(args)
    if args.duration is not None:
        spec = replace(spec, duration=float(args.duration))
    out = args.out if args.out is not None else (spec.logging.out or Path("out") / spec.name)
    start = time.time()
    _run_cell_spec(spec, out, args.seed, console)
    report_outputs(console, written_since(out, start), f"{spec.name}: outputs")
    return EXIT_OK


def _bench(args: argparse.Namespace) -> int:
    if args.record and args.quick:
        _refuse("--record", "cannot be combined with --quick: smoke figures never go into the record")
    out: Path = args.out
    if args.record:  # the record: docs/benchmarks.md and its figures in docs/img/
        markdown = Path("docs") / "benchmarks.md"
        if not markdown.is_file():
            _refuse(
                "--record", f"updates docs/benchmarks.md: run it from the repository's root (no {markdown.resolve()})"
            )
    else:
        markdown = out / "benchmarks.md"
    console = _console()
    import json

    from ._progress import phase, report_outputs, warm_up_text, written_since

    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    with phase(console, f"loading the {args.suite} suite"):
        module = importlib.import_module(SUITES[args.suite])
    kind = "a quick smoke run, not for the record" if args.quick else "the full run"
    console.print(f"bench {args.suite} ({kind}): {warm_up_text()}, then the suite's tables", highlight=False)
    # the suite writes its section into `markdown` and its figures into `out` and `img/` beside `markdown`
    results = module.run(quick=args.quick, markdown=markdown, out=out)
    (out / f"{args.suite}.json").write_text(json.dumps(results, indent=2, default=str))
    files = [
        p
        for folder in {out, out / "img", markdown.parent, markdown.parent / "img"}
        for p in written_since(folder, start)
    ]
    report_outputs(console, sorted(set(files)), f"bench {args.suite}: outputs")
    return EXIT_OK


def _demo(args: argparse.Namespace) -> int:
    console = _console()
    from ._progress import phase, report_outputs, written_since

    start = time.time()
    with phase(console, "loading safecobot (imports numpy, Numba)"):
        from .demo import run_demo
    run_demo(args.out, console)
    report_outputs(console, written_since(args.out, start), "demo: outputs")
    return EXIT_OK


def _check_port(host: str, port: int) -> None:
    from ._serving import check_port_free

    check_port_free(host, port)


def _serve_tim(args: argparse.Namespace) -> int:
    _check_port(args.host, args.port)
    console = _console()
    console.print(
        "starting the simulated TiM5xx: builds the twin cell (compiles Numba kernels on the first run) ...",
        highlight=False,
    )
    from .tim_device import serve

    serve(host=args.host, port=args.port, beams=args.beams, seed=args.seed, duration=args.duration, console=console)
    return EXIT_OK


def _serve_kst(args: argparse.Namespace) -> int:
    _check_port(args.host, args.port)
    console = _console()
    console.print(
        "starting the simulated KST server: builds the twin (compiles Numba kernels on the first run) ...",
        highlight=False,
    )
    from .kst_device import serve

    serve(
        host=args.host,
        port=args.port,
        robot=args.robot,
        flange=args.flange,
        impedance_stop=args.impedance_stop,
        duration=args.duration,
        console=console,
    )
    return EXIT_OK


# ------------------------------------------------------------------------------------------- serve cell
#: The cell ``serve cell`` serves unless told (a packaged cell).
SERVED_DEFAULT = "assembly"
#: Where ``serve cell`` sends the IMU stream unless told (``udp://127.0.0.1:5005``, the cell's default).
IMU_TO_DEFAULT = ("127.0.0.1", 5005)


def _imu_destination(text: str) -> tuple[str, int]:
    """``--imu-to HOST:PORT`` (``[IPv6]:PORT``) -> (host, port); the port is required (1..65535)."""
    value = text.strip()
    if value.startswith("["):
        host, _, rest = value[1:].partition("]")
        port_text = rest[1:] if rest.startswith(":") else ""
    else:
        host, _, port_text = value.rpartition(":")
    if not host or (":" in host and not value.startswith("[")):
        raise argparse.ArgumentTypeError(f"must be HOST:PORT (e.g. 127.0.0.1:5005, [::1]:5005), got {text!r}")
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise argparse.ArgumentTypeError(f"must be HOST:PORT with a port in 1..65535, got {text!r}")
    return host, int(port_text)


def _add_serve_cell(devices) -> None:
    """``safecobot serve cell``: a scenario's twin cell over KST, CoLa and the IMU stream at once."""
    cell = devices.add_parser(
        "cell",
        help="a scenario's whole twin cell over the real protocols (KST, TiM CoLa, IMU UDP) at once",
        description="Serve a scenario's twin cell as its real devices would be reached, in one process and\n"
        "one world: the robot as a KUKA Sunrise Toolbox server, the laser scanner as a SICK TiM5xx\n"
        "(CoLa A and B), the coworker's IMUs as the UDP IMU stream. The world is paced in real time;\n"
        "it waits, with the coworker out of the cell, until the first motion command (a runtime's\n"
        "loop start), so the runtime meets the scenario from its beginning and learns the laser\n"
        "background of the empty cell first. Stopping (Ctrl-C, SIGTERM or --duration) writes the\n"
        "ground truth (min_true_distance_m, contact, contact_while_moving) to OUT/metrics.json.\n\n"
        "Run a runtime against it, e.g.:\n"
        "  safecobot run assembly --robot kst://127.0.0.1:30001 --scanner tim://127.0.0.1:2112 \\\n"
        "      --imus udp://127.0.0.1:5005\n\n"
        "SCENARIO: a packaged cell (" + ", ".join(v.packaged_cells()) + ") or a cell file (TOML), whose\n"
        "[twin] part (layout, coworker, fixtures) and task start make the world.",
        formatter_class=_Formatter,
    )
    cell.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?",
        default=SERVED_DEFAULT,
        type=v.cell_file,
        help=f"the packaged cell or cell file whose twin is served [default: {SERVED_DEFAULT}]",
    )
    cell.add_argument(
        "--host",
        metavar="ADDRESS",
        type=v.host,
        default="127.0.0.1",
        help="IP address the KST and TiM servers listen on (loopback unless told otherwise) [default: 127.0.0.1]",
    )
    cell.add_argument(
        "--kst-port",
        metavar="PORT",
        type=v.port,
        default=30001,
        help="TCP port of the robot's KST server, 0..65535; 0 = any free port (printed) [default: 30001]",
    )
    cell.add_argument(
        "--tim-port",
        metavar="PORT",
        type=v.port,
        default=2112,
        help="TCP port of the TiM scanner, 0..65535; 0 = any free port (printed) [default: 2112]",
    )
    cell.add_argument(
        "--imu-to",
        metavar="HOST:PORT",
        type=_imu_destination,
        default=IMU_TO_DEFAULT,
        help="where the IMU datagrams go (the runtime's udp://BIND:PORT) [default: 127.0.0.1:5005]",
    )
    cell.add_argument(
        "--seed",
        metavar="N",
        type=v.seed,
        default=0,
        help=f"seed of the coworker's sway and every sensor's noise, 0..{v.SEED_MAX} [default: 0]",
    )
    cell.add_argument(
        "--out",
        metavar="DIR",
        type=v.output_folder,
        default=None,
        help="folder of metrics.json (the ground truth) [default: out/serve-SCENARIO]",
    )
    cell.add_argument(
        "--duration", metavar="S", type=v.duration, help="stop after this many wall seconds [s] [default: Ctrl-C]"
    )
    cell.set_defaults(handler=_serve_cell)


def _served_cell_spec(name: str):
    """The cell whose twin is served: a packaged cell by name, or a cell file."""
    from ..cell import files

    if name in v.packaged_cells() and not Path(name).exists():
        return files.packaged(name)
    return files.load_cell_file(name)


def _serve_cell(args: argparse.Namespace) -> int:
    kst_port, tim_port = args.kst_port, args.tim_port
    if kst_port and kst_port == tim_port:
        _refuse("--tim-port", f"{tim_port} is also the --kst-port: the two servers need two ports")
    _check_port(args.host, kst_port)
    _check_port(args.host, tim_port)
    out = Path("out") / f"serve-{Path(args.scenario).stem}" if args.out is None else args.out
    console = _console()
    from ._progress import phase

    with phase(console, f"serve cell {args.scenario}: building the twin world (imports numpy, Numba, MuJoCo)"):
        from ..cell.serve import CellServer

        server = CellServer(
            _served_cell_spec(args.scenario),
            seed=args.seed,
            host=args.host,
            kst_port=kst_port,
            tim_port=tim_port,
            imu_to=args.imu_to,
        )
    from ._serving import serve_cell_until_stopped

    previous = _sigterm_as_ctrl_c()  # `kill PID` stops it as Ctrl-C does: the metrics are written
    try:
        serve_cell_until_stopped(server, out, args.duration, console)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return EXIT_OK


def _view_target(target: str) -> str:
    """``teach``, a live scenario, or a readable file (the recording); anything else is refused here."""
    if target in ("teach", *LIVE):
        return target
    try:
        v.readable_file(target)
    except argparse.ArgumentTypeError as exc:
        _refuse(
            "TARGET",
            f"must be 'teach', a live scenario ({', '.join(LIVE)}) or a recording file (.npz): {exc}",
        )
    return target


def _view(args: argparse.Namespace) -> int:
    target = _view_target(args.target)
    live, teach = target in LIVE, target == "teach"
    given = {k for k in ("kst", "kst_timeout", "program", "seed", "duration", "speed") if getattr(args, k) is not None}
    if args.fast:
        given.add("fast")
    only = {
        "kst": (teach, "teach mode only ('safecobot view teach --kst HOST[:PORT]')"),
        "kst_timeout": (args.kst is not None, "--kst only"),
        "program": (teach, "teach mode only"),
        "fast": (teach and args.kst is None, "the twin's teach mode only: a real robot runs in real time"),
        "seed": (live, "live scenarios only"),
        "duration": (live, "live scenarios only"),
        "speed": (live, "live scenarios only"),
    }
    for key in given:
        ok, where = only[key]
        if not ok:
            _refuse(f"--{key.replace('_', '-')}", f"applies to {where}, not to {target!r}")
    _check_port(args.host, args.port)
    console = _console()
    from ._progress import phase, report_outputs, written_since

    start = time.time()
    if teach:
        what = "the teach page: builds the twin" if args.kst is None else f"the teach page: connects to {args.kst}"
    else:
        what = f"the live view of {target}" if live else f"the replay of {target}"
    with phase(console, f"starting {what}", compiles=True):
        from .viewer.server import open_viewer

        handle = open_viewer(
            target,
            host=args.host,
            port=args.port,
            robot=args.robot,
            program=None if args.program is None else str(args.program),
            realtime=not args.fast,
            out=None if args.out is None else str(args.out),
            seed=0 if args.seed is None else args.seed,
            duration=args.duration,
            speed=1.0 if args.speed is None else args.speed,
            kst=args.kst,
            kst_timeout=3.0 if args.kst_timeout is None else args.kst_timeout,
        )
    previous = None
    try:
        previous = _sigterm_as_ctrl_c()  # `kill PID` also closes the page cleanly (a real robot is handed back)
        console.print(f"safecobot view ({handle.mode}): open {handle.url} (Ctrl-C to stop)", highlight=False)
        for line in handle.saves:
            console.print(line, highlight=False, soft_wrap=True)
        t_end = None if args.serve_for is None else time.monotonic() + args.serve_for
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        handle.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if handle.out is not None:  # teach and live pages write; a replay does not
        files = written_since(handle.out, start)
        if handle.program is not None and handle.program.parent.resolve() != handle.out.resolve():
            files += [p for p in written_since(handle.program.parent, start) if p.name == handle.program.name]
        report_outputs(console, files, "view: files written")
    return EXIT_OK


def _sigterm_as_ctrl_c() -> Callable | None:
    """Make SIGTERM raise KeyboardInterrupt (main thread only); returns the previous handler or None."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    return previous if callable(previous) else None


# ------------------------------------------------------------------------------------------- entry
def one_line(exc: BaseException) -> str:
    """An error as one line: its message with line breaks folded (an OSError with its file name)."""
    if isinstance(exc, OSError) and not isinstance(exc, (DeviceConnectionError, DeviceTimeoutError)):
        if exc.filename is not None and exc.strerror:
            return f"{exc.filename}: {exc.strerror}"
        text = exc.strerror or str(exc)
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def run_command(prog: str, handler: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run one command at the CLI boundary: bad input becomes one line on stderr and exit code 2, Ctrl-C
    exit code 130; any other exception is a bug and propagates with its traceback (exit code 1)."""
    try:
        return handler(args)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BAD_INPUT as exc:
        print(f"{prog}: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit code."""
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv:
        parser.print_help()
        return EXIT_OK
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a bad option (2, message already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    prog = " ".join(
        x for x in ("safecobot", args.command, getattr(args, "device", None), getattr(args, "action", None)) if x
    )
    # before any command imports mujoco (a bench suite does so directly): offscreen rendering (EGL)
    # without a screen, as the twin's reports and the HMI need
    from .._gl import prefer_headless_gl

    prefer_headless_gl()
    return run_command(prog, args.handler, args)


if __name__ == "__main__":
    sys.exit(main())
