"""``safecobot view``: one viser server on a loopback port showing teach mode, a replay or a live scenario.

``target`` picks the page: ``"teach"`` (or None) the teach HMI on the twin, or with
``kst="HOST[:PORT]"`` on a real iiwa through its KUKA Sunrise Toolbox server
(:func:`~safecobot.apps.viewer.teach.kst_teach_session`); an existing ``.npz`` file a recorded run
(:class:`~safecobot.sim.Recording`) with a time slider; a scenario name
(:data:`~safecobot.apps.viewer.live.LIVE_SCENARIOS`) the live view of that scenario running.

Like every server of the command line, a port in use is refused (ConfigurationError) rather than
moved past (viser by itself would try the next ports); port 0 takes any free port
(:attr:`ViewerHandle.url` has the real one).
"""

from __future__ import annotations

import ipaddress
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import ConfigurationError, FileFormatError
from .._cli_values import KST_DEFAULT_PORT, parse_kst_address
from .._serving import check_port_free

#: The browser tab's title of each kind of page.
TITLES = {"teach": "safecobot — teach", "replay": "safecobot — replay", "live": "safecobot — live"}


@dataclass
class ViewerHandle:
    """A running page: ``server`` (viser), ``page`` (TeachPage, ReplayPage or LiveScenario), ``url``.

    ``out`` is the folder the page writes into (recordings, reports; None for a replay), ``program``
    the program file of teach mode's Save program, ``saves`` what the page writes where, in words.
    """

    server: object
    page: object
    url: str
    mode: str
    out: Path | None = None
    program: Path | None = None
    saves: tuple[str, ...] = field(default_factory=tuple)

    def close(self) -> None:
        close = getattr(self.page, "close", None)
        if close is not None:
            close()
        stop = getattr(self.server, "stop", None)
        if stop is not None:
            stop()


def check_endpoint(host: str, port: int) -> None:
    """Raise ConfigurationError for a host that is not an IP address / ``localhost`` or a port outside
    0..65535 (0: any free port)."""
    if host != "localhost":
        try:
            ipaddress.ip_address(host)
        except ValueError:
            raise ConfigurationError(f"--host must be an IP address or localhost, got {host!r}") from None
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ConfigurationError(f"--port must be an integer in 0..65535 (0: any free port), got {port!r}")


def _robot(name: str):
    from ... import robots

    if name not in ("iiwa14", "iiwa7"):
        raise ConfigurationError(f"--robot must be iiwa14 or iiwa7, got {name!r}")
    return getattr(robots, name)("media_flange_electric")


def open_viewer(
    target: str | None = None,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    robot: str = "iiwa14",
    program: str | None = None,
    realtime: bool = True,
    out: str | None = None,
    seed: int = 0,
    duration: float | None = None,
    speed: float = 1.0,
    kst: str | None = None,
    kst_timeout: float = 3.0,
) -> ViewerHandle:
    """Start the server and the page for ``target`` (see the module docstring); returns at once.

    ``kst`` (teach mode only): ``"HOST[:PORT]"`` of a KST server; the teach page then drives that
    robot (connected, in DirectServo joints, before the page starts; handed back by
    :meth:`ViewerHandle.close`). ``kst_timeout`` [s] bounds the connect and every request.

    Raises
    ------
    ConfigurationError
        A bad host, port (or one in use), robot, target or combination of options.
    FileFormatError
        A program or recording file that cannot be read as one (ProgramFileError for programs).
    DeviceConnectionError, DeviceTimeoutError
        A KST server that does not answer.
    """
    from ...control.program import load_program
    from ...sim.recorder import load_recording
    from .live import LIVE_SCENARIOS, LiveScenario
    from .replay import Replay
    from .replay_page import ReplayPage
    from .teach import kst_teach_session, twin_teach_session
    from .teach_page import TeachPage

    check_endpoint(host, port)
    kst_address = None
    if kst is not None:
        if target not in (None, "teach"):
            raise ConfigurationError(
                f"--kst applies to teach mode only ('safecobot view teach --kst HOST[:PORT]'), not to {target!r}"
            )
        if not realtime:
            raise ConfigurationError("--fast applies to the twin only: a real robot runs in real time")
        kst_address = parse_kst_address(kst)
    if target not in (None, "teach") and target not in LIVE_SCENARIOS and not Path(target).is_file():
        raise ConfigurationError(
            f"{target!r} is neither 'teach', a live scenario ({', '.join(LIVE_SCENARIOS)}) nor an "
            "existing recording file (.npz)"
        )
    check_port_free(host, port)  # before a twin is built or a robot connected
    # an existing program file is loaded (a bad one fails before the server starts); a new name is where Save writes
    prog = load_program(program) if program is not None and Path(program).exists() else None
    page: Any  # TeachPage, LiveScenario or ReplayPage
    if target in (None, "teach"):
        if prog is not None and prog.n != 7:  # before connecting to a robot or building the twin
            raise ConfigurationError(f"{program}: the program is for {prog.n} joints, the iiwa has 7")
        out_dir = Path(out or "out/teach")
        program_path = Path(program) if program is not None else out_dir / "program.json"
        pacing: dict[str, Any]
        if kst_address is None:
            session = twin_teach_session(robot)
            mode, pacing = "teach", dict(realtime=realtime)
        else:
            session = kst_teach_session(*kst_address, robot, timeout=kst_timeout)  # connected, in DirectServo
            mode = "teach, real robot"
            pacing = dict(robot_paced=True, robot_label=f"{robot} through KST {kst_address[0]}:{kst_address[1]}")
        server = None
        try:  # until the page's robot thread runs, handing a real robot back is up to us
            if prog is not None:
                session.load(prog)
            server = _server(host, port, TITLES["teach"] + ("" if kst_address is None else " (real robot)"))
            page = TeachPage(
                server,
                session,
                program_path=str(program_path),
                recording_path=out_dir / "recording.npz",
                **pacing,
            ).start()
        except BaseException:
            session.close()  # a no-op on the twin
            if server is not None:
                server.stop()
            raise
        handle = ViewerHandle(
            server,
            page,
            "",
            mode,
            out_dir,
            program_path,
            (
                f"Save program writes {program_path.resolve()}",
                f"Save recording writes {(out_dir / 'recording.npz').resolve()}",
            ),
        )
    elif target in LIVE_SCENARIOS:
        out_dir = Path(out or f"out/view-{target}")
        server = _server(host, port, TITLES["live"])
        try:
            page = LiveScenario(server, target, out=out_dir, seed=seed, duration=duration, speed=speed).start()
        except BaseException:
            server.stop()
            raise
        handle = ViewerHandle(
            server,
            page,
            "",
            "live",
            out_dir,
            None,
            (f"when the run ends, recording.npz, report.html and metrics.json go to {out_dir.resolve()}",),
        )
    else:
        try:
            rec = load_recording(target)
        except FileFormatError:
            raise
        except (ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:  # what numpy raises for a non-.npz
            raise FileFormatError(
                f"{target}: not a recording written by safecobot (not an .npz archive of Recorder.save: "
                f"{type(exc).__name__})",
                path=str(target),
            ) from None
        replay = Replay(_robot(robot), rec)
        server = _server(host, port, TITLES["replay"])
        try:
            page = ReplayPage(server, replay, title=Path(target).name).start()
        except BaseException:
            server.stop()
            raise
        handle = ViewerHandle(server, page, "", "replay")
    server.scene.set_up_direction("+z")
    server.initial_camera.position = (1.55, -1.2, 1.05)
    server.initial_camera.look_at = (0.4, 0.0, 0.45)
    server.initial_camera.up = (0.0, 0.0, 1.0)
    handle.url = f"http://{host}:{server.get_port()}"
    return handle


def _server(host: str, port: int, title: str):
    """A viser server on exactly ``host:port`` (port 0: any free one) whose page is called ``title``.

    viser moves to the next port by itself when one is in use; that is refused here: a server that
    did not get the port asked for is stopped and ConfigurationError raised.
    """
    import viser

    from .view import set_page_title

    server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
    if port != 0 and server.get_port() != port:
        server.stop()
        raise ConfigurationError(
            f"--port {port}: cannot listen on {host}:{port} (address already in use); choose another port, "
            "or --port 0 for any free one"
        )
    set_page_title(server, title)
    return server


__all__ = ["open_viewer", "ViewerHandle", "check_endpoint", "parse_kst_address", "KST_DEFAULT_PORT", "TITLES"]
