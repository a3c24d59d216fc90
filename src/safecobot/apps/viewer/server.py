"""``safecobot view``: one viser server on a loopback port showing teach mode, a replay or a live scenario.

``target`` picks the page: ``"teach"`` (or None) the teach HMI on the twin, or with
``kst="HOST[:PORT]"`` on a real iiwa through its KUKA Sunrise Toolbox server
(:func:`~safecobot.apps.viewer.teach.kst_teach_session`); an existing ``.npz`` file a recorded run
(:class:`~safecobot.sim.Recording`) with a time slider; a scenario name
(:data:`~safecobot.apps.viewer.live.LIVE_SCENARIOS`) the live view of that scenario running.
"""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass
from pathlib import Path

from ...errors import ModelError
from ...interfaces.kst.codec import DEFAULT_PORT


@dataclass
class ViewerHandle:
    """A running page: ``server`` (viser), ``page`` (TeachPage, ReplayPage or LiveScenario), ``url``."""

    server: object
    page: object
    url: str
    mode: str

    def close(self) -> None:
        close = getattr(self.page, "close", None)
        if close is not None:
            close()
        self.server.stop()


def check_endpoint(host: str, port: int) -> None:
    """Raise ModelError for a host that is not an IP address / ``localhost`` or a port outside 1..65535."""
    if host != "localhost":
        try:
            ipaddress.ip_address(host)
        except ValueError:
            raise ModelError(f"--host must be an IP address or localhost, got {host!r}") from None
    if not isinstance(port, int) or not 1 <= port <= 65535:
        raise ModelError(f"--port must be an integer in 1..65535, got {port!r}")


#: Port of the KUKA Sunrise Toolbox server (``MatlabToolboxServer``) when ``--kst`` names none.
KST_DEFAULT_PORT = DEFAULT_PORT


def parse_kst_address(text: str) -> tuple[str, int]:
    """``"HOST"``, ``"HOST:PORT"``, ``"[IPv6]:PORT"`` or a bare IPv6 address -> (host, port).

    The port defaults to :data:`KST_DEFAULT_PORT` (30001); a bad one raises ModelError.
    """
    if not isinstance(text, str) or not text.strip():
        raise ModelError(f"--kst must be HOST or HOST:PORT (e.g. 172.31.1.147:30001), got {text!r}")
    text = text.strip()
    port_text = None
    if text.startswith("["):
        host, sep, rest = text[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise ModelError(f"--kst: an IPv6 address with a port is written [ADDRESS]:PORT, got {text!r}")
        port_text = rest[1:] if rest else None
    elif text.count(":") == 1:
        host, port_text = text.split(":")
    else:
        host = text  # a host name, an IPv4 address, or a bare IPv6 address
    if not host:
        raise ModelError(f"--kst: the host is missing in {text!r}")
    if port_text is None:
        return host, KST_DEFAULT_PORT
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ModelError(f"--kst: the port must be an integer in 1..65535, got {port_text!r} in {text!r}")
    return host, int(port_text)


def _robot(name: str):
    from ... import robots

    if name not in ("iiwa14", "iiwa7"):
        raise ModelError(f"robot must be iiwa14 or iiwa7, got {name!r}")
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
    A KST server that does not answer raises ConnectionClosedError or DeviceTimeoutError.
    """
    import viser

    from ...sim.recorder import load_recording
    from .live import LIVE_SCENARIOS, LiveScenario
    from .program import load_program
    from .replay import Replay
    from .replay_page import ReplayPage
    from .teach import kst_teach_session, twin_teach_session
    from .teach_page import TeachPage

    check_endpoint(host, port)
    if kst is not None:
        if target not in (None, "teach"):
            raise ModelError(
                f"--kst applies to teach mode only ('safecobot view teach --kst HOST[:PORT]'), not to {target!r}"
            )
        if not realtime:
            raise ModelError("--fast applies to the twin only: a real robot runs in real time")
        kst_address = parse_kst_address(kst)
    if target not in (None, "teach") and target not in LIVE_SCENARIOS and not Path(target).is_file():
        raise ModelError(
            f"{target!r} is neither 'teach', a live scenario ({', '.join(LIVE_SCENARIOS)}) nor an "
            "existing recording file (.npz)"
        )
    # an existing program file is loaded (a bad one fails before the server starts); a new name is where Save writes
    prog = load_program(program) if program is not None and Path(program).exists() else None
    if target in (None, "teach"):
        if prog is not None and prog.n != 7:  # before connecting to a robot or building the twin
            raise ModelError(f"{program}: the program is for {prog.n} joints, the iiwa has 7")
        if kst is None:
            session = twin_teach_session(robot)
            label, mode, pacing = "safecobot teach", "teach", dict(realtime=realtime)
        else:
            session = kst_teach_session(*kst_address, robot, timeout=kst_timeout)  # connected, in DirectServo
            label, mode = "safecobot teach (real robot)", "teach, real robot"
            pacing = dict(robot_paced=True, robot_label=f"{robot} through KST {kst_address[0]}:{kst_address[1]}")
        server = None
        try:  # until the page's robot thread runs, handing a real robot back is up to us
            if prog is not None:
                session.load(prog)
            server = viser.ViserServer(host=host, port=port, label=label, verbose=False)
            out_dir = Path(out or "out/teach")
            page = TeachPage(
                server,
                session,
                program_path=program or str(out_dir / "program.json"),
                recording_path=out_dir / "recording.npz",
                **pacing,
            ).start()
        except BaseException:
            session.close()  # a no-op on the twin
            if server is not None:
                server.stop()
            raise
    elif target in LIVE_SCENARIOS:
        server = viser.ViserServer(host=host, port=port, label=f"safecobot {target}", verbose=False)
        page = LiveScenario(
            server, target, out=out or f"out/view-{target}", seed=seed, duration=duration, speed=speed
        ).start()
        mode = "live"
    else:
        try:
            rec = load_recording(target)
        except (OSError, ValueError, KeyError) as exc:
            raise ModelError(f"{target}: not a recording written by safecobot ({exc})") from None
        replay = Replay(_robot(robot), rec)
        server = viser.ViserServer(host=host, port=port, label="safecobot replay", verbose=False)
        page = ReplayPage(server, replay, title=Path(target).name).start()
        mode = "replay"
    server.scene.set_up_direction("+z")
    server.initial_camera.position = (1.55, -1.2, 1.05)
    server.initial_camera.look_at = (0.4, 0.0, 0.45)
    server.initial_camera.up = (0.0, 0.0, 1.0)
    return ViewerHandle(server, page, f"http://{host}:{server.get_port()}", mode)


__all__ = ["open_viewer", "ViewerHandle", "check_endpoint", "parse_kst_address", "KST_DEFAULT_PORT"]
