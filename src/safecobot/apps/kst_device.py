"""``safecobot serve kst``: the twin's iiwa served as a simulated KUKA Sunrise Toolbox server on TCP.

A :class:`~safecobot.sim.TwinRobot` (iiwa 14 or 7 in the MuJoCo cell, at the KST home pose)
stands behind a :class:`~safecobot.interfaces.kst.KstServer`: the server's controller thread steps
the twin once per millisecond of wall time, plays PTP motions with jerk-limited timing and follows
the servo streams, so our ``KstClient``, the original iiwaPy3 and the MATLAB KST class can drive it
as they would drive a real robot (default port 30001, loopback only unless ``--host`` says so).
"""

from __future__ import annotations

from rich.console import Console

from .. import robots
from ..errors import ConfigurationError
from ..interfaces.kst import KstServer
from ..sim import TwinRobot
from ._serving import serve_until_stopped

ROBOTS = {"iiwa14": robots.iiwa14, "iiwa7": robots.iiwa7}


def make_twin(robot: str = "iiwa14", flange: str = "none", q0=None) -> TwinRobot:
    """The twin behind the simulated server, holding ``q0`` (default the KST home pose).

    Raises
    ------
    ConfigurationError
        An unknown ``robot``.
    """
    if robot not in ROBOTS:
        raise ConfigurationError(f"--robot must be one of {sorted(ROBOTS)}, got {robot!r}")
    model = ROBOTS[robot](flange)
    q0 = robots.HOME if q0 is None else q0
    twin = TwinRobot(model, q0=q0)
    twin.command_joint_positions(q0)
    return twin


def serve(
    host: str = "127.0.0.1",
    port: int = 30001,
    robot: str = "iiwa14",
    flange: str = "none",
    impedance_stop: str = "auto",
    duration: float | None = None,
    console: Console | None = None,
) -> int:
    """Run the simulated KST server until ``duration`` [s] of wall time has passed, or Ctrl-C.

    Returns the number of client sessions served.

    Raises
    ------
    ConfigurationError
        An unknown ``robot``, ``duration`` <= 0, or a bad server setting (``port``, ``impedance_stop``).
    """
    console = console or Console()
    if duration is not None and not duration > 0:
        raise ConfigurationError(f"--duration must be > 0 s, got {duration}")
    twin = make_twin(robot, flange)
    server = KstServer(twin, host, port, impedance_stop=impedance_stop)
    banner = (
        f"KST server simulator listening on {{host}}:{{port}} ({robot}, flange {flange}, 1 kHz twin); Ctrl-C stops it"
    )
    serve_until_stopped(server, banner, duration, console)
    console.print(
        f"served {server.sessions} sessions, {server.naks} requests answered nak, "
        f"{server.controller.missed_deadlines} control cycles late",
        highlight=False,
        soft_wrap=True,
    )
    return server.sessions
