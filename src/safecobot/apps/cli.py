"""``safecobot`` command-line interface."""

from __future__ import annotations

import importlib
import inspect
import json
import signal
import threading
from pathlib import Path

import typer
from rich.console import Console

from .._gl import prefer_headless_gl
from .bench import SUITES

prefer_headless_gl()  # offscreen rendering of the twin, before mujoco is imported

app = typer.Typer(add_completion=False, no_args_is_help=True, help="safecobot: safe human-robot collaboration toolkit")
console = Console()


@app.command()
def bench(
    suite: str = typer.Argument(..., help=f"benchmark suite: {', '.join(SUITES)}"),
    quick: bool = typer.Option(False, "--quick", help="fewer sizes and rounds (a smoke run, not for the record)"),
    markdown: Path = typer.Option(Path("docs/benchmarks.md"), "--markdown", help="markdown file to update"),
    out: Path = typer.Option(Path("out/bench"), "--out", help="folder for figures and JSON results"),
) -> None:
    """Run a benchmark suite side by side against the baselines and record it."""
    if suite not in SUITES:
        console.print(f"[red]unknown suite {suite!r}; choose one of {', '.join(SUITES)}[/red]")
        raise typer.Exit(2)
    module = importlib.import_module(SUITES[suite])
    out.mkdir(parents=True, exist_ok=True)
    results = module.run(quick=quick, markdown=markdown, out=out)
    (out / f"{suite}.json").write_text(json.dumps(results, indent=2))
    console.print(f"wrote {markdown} and {out / (suite + '.json')}")


@app.command()
def run(
    scenario: str = typer.Argument(..., help="scenario name (see `safecobot run --help`)"),
    out: Path = typer.Option(None, "--out", help="output folder (default out/<scenario>)"),
    seed: int = typer.Option(0, "--seed", help="seed of every random choice (reproducible runs)"),
    duration: float = typer.Option(None, "--duration", help="simulated duration [s] (scenario default if omitted)"),
    human_speed: float = typer.Option(None, "--human-speed", help="coworker walking speed [m/s] (avoidance scenarios)"),
    scene: str = typer.Option(
        None, "--scene", help="scene variant (newton-planar: cluttered-start, the default, or open)"
    ),
) -> None:
    """Run a thesis experiment on the twin; writes metrics.json and report.html into --out."""
    from .scenarios import SCENARIOS

    if scenario not in SCENARIOS:
        console.print(f"[red]unknown scenario {scenario!r}; choose one of {', '.join(SCENARIOS)}[/red]")
        raise typer.Exit(2)
    if duration is not None and not duration > 0:
        console.print(f"[red]--duration must be > 0 s, got {duration}[/red]")
        raise typer.Exit(2)
    module = importlib.import_module(SCENARIOS[scenario])
    out = Path("out") / scenario if out is None else out
    extra = {}
    if human_speed is not None:
        if "human_speed" not in inspect.signature(module.run).parameters:
            console.print(f"[red]--human-speed does not apply to {scenario!r}[/red]")
            raise typer.Exit(2)
        if not 0.05 <= human_speed <= 2.0:
            console.print(f"[red]--human-speed must lie in [0.05, 2.0] m/s, got {human_speed}[/red]")
            raise typer.Exit(2)
        extra["human_speed"] = human_speed
    if scene is not None:
        scenes = getattr(module, "SCENES", None)
        if scenes is None or "scene" not in inspect.signature(module.run).parameters:
            console.print(f"[red]--scene does not apply to {scenario!r}[/red]")
            raise typer.Exit(2)
        if scene not in scenes:
            console.print(f"[red]unknown scene {scene!r} for {scenario!r}; choose one of {', '.join(scenes)}[/red]")
            raise typer.Exit(2)
        extra["scene"] = scene
    metrics = module.run(out=out, seed=seed, duration=duration, console=console, **extra)
    console.print(json.dumps(metrics, indent=2, default=str))


@app.command()
def demo(out: Path = typer.Option(Path("out/demo"), "--out", help="folder for the figure and metrics")) -> None:
    """Short showcase of what exists: iiwa14 kinematics and dynamics along a motion, with a figure."""
    from .demo import run_demo

    run_demo(out, console)


serve_app = typer.Typer(no_args_is_help=True, help="run a simulated device on TCP, fed by the twin")
app.add_typer(serve_app, name="serve")


@serve_app.command("tim")
def serve_tim(
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on"),
    port: int = typer.Option(2112, "--port", help="TCP port (2112 on the real TiM5xx)"),
    beams: int = typer.Option(811, "--beams", help="811 (TiM561/571, 0.333 deg) or 271 (TiM551, 1 deg)"),
    seed: int = typer.Option(0, "--seed", help="seed of the coworker's sway and the range noise"),
    duration: float = typer.Option(None, "--duration", help="stop after this many seconds (default: until Ctrl-C)"),
) -> None:
    """Serve the twin cell's laser scanner as a simulated SICK TiM5xx (CoLa A/B, 15 Hz, real time)."""
    from ..errors import ModelError
    from .tim_device import serve

    try:
        serve(host=host, port=port, beams=beams, seed=seed, duration=duration, console=console)
    except (ModelError, OSError) as exc:
        console.print(f"[red]{exc}[/red]")
        raise typer.Exit(2)


@serve_app.command("kst")
def serve_kst(
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (loopback unless told otherwise)"),
    port: int = typer.Option(30001, "--port", help="TCP port (30001 on the real KST server)"),
    robot: str = typer.Option("iiwa14", "--robot", help="iiwa14 or iiwa7"),
    flange: str = typer.Option("none", "--flange", help="media flange (none, media_flange_electric, ...)"),
    impedance_stop: str = typer.Option(
        "auto", "--impedance-stop", help="replies to an impedance stop: auto, faithful (2 done) or lenient (1)"
    ),
    duration: float = typer.Option(None, "--duration", help="stop after this many seconds (default: until Ctrl-C)"),
) -> None:
    """Serve the twin's iiwa as a simulated KUKA Sunrise Toolbox server (KST protocol, real time)."""
    from ..errors import ModelError
    from .kst_device import serve

    try:
        serve(
            host=host,
            port=port,
            robot=robot,
            flange=flange,
            impedance_stop=impedance_stop,
            duration=duration,
            console=console,
        )
    except (ModelError, OSError) as exc:
        console.print(f"[red]{exc}[/red]")
        raise typer.Exit(2)


@app.command()
def view(
    target: str = typer.Argument(
        "teach",
        help="'teach' (teach mode on the twin, or with --kst on a real iiwa), "
        "a recording (.npz) to replay, "
        "or a live scenario: avoid-arm, avoid-approach, assembly, newton-iiwa",
    ),
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (loopback unless told otherwise)"),
    port: int = typer.Option(8080, "--port", help="TCP port of the page"),
    robot: str = typer.Option(
        "iiwa14", "--robot", help="iiwa14 or iiwa7 (teach mode and replays; with --kst: the robot behind the server)"
    ),
    kst: str = typer.Option(
        None,
        "--kst",
        metavar="HOST[:PORT]",
        help="teach mode on a real iiwa: its KUKA Sunrise Toolbox server (MatlabToolboxServer; "
        "port 30001 if none given), e.g. 172.31.1.147. Jog is off: push the handle",
    ),
    kst_timeout: float = typer.Option(
        3.0, "--kst-timeout", help="with --kst: timeout of the connect and of every request [s]"
    ),
    program: Path = typer.Option(
        None, "--program", help="teach mode: program file (JSON): loaded if it exists, Save program writes it"
    ),
    out: Path = typer.Option(None, "--out", help="folder for recordings, reports and programs"),
    seed: int = typer.Option(0, "--seed", help="live scenario: seed"),
    duration: float = typer.Option(None, "--duration", help="live scenario: simulated duration [s]"),
    speed: float = typer.Option(1.0, "--speed", help="live scenario: x real time (0 = as fast as possible)"),
    fast: bool = typer.Option(False, "--fast", help="teach mode: run the twin as fast as the CPU allows"),
    serve_for: float = typer.Option(None, "--serve-for", help="stop after this many wall seconds (default: Ctrl-C)"),
) -> None:
    """Serve the web HMI: 3-D view of the cell, replay with a time slider, or teach mode on the twin or a real iiwa.

    The page is no enabling device and no emergency stop: on a real robot keep the robot's own (see docs/hmi.md).
    """
    import time

    from ..errors import SafecobotError
    from .viewer.server import open_viewer

    try:
        handle = open_viewer(
            target,
            host=host,
            port=port,
            robot=robot,
            program=None if program is None else str(program),
            realtime=not fast,
            out=None if out is None else str(out),
            seed=seed,
            duration=duration,
            speed=speed,
            kst=kst,
            kst_timeout=kst_timeout,
        )
    except (SafecobotError, OSError) as exc:
        console.print(f"[red]{exc}[/red]")
        raise typer.Exit(2)
    previous = None
    try:
        previous = _sigterm_as_ctrl_c()  # `kill PID` also closes the page cleanly (a real robot is handed back)
        console.print(f"safecobot view ({handle.mode}): open {handle.url} (Ctrl-C to stop)")
        t_end = None if serve_for is None else time.monotonic() + serve_for
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        handle.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _sigterm_as_ctrl_c():
    """Make SIGTERM raise KeyboardInterrupt (main thread only); returns the previous handler or None."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, handler)


def main() -> None:  # console-script entry point
    app()


if __name__ == "__main__":
    main()
