"""``safecobot serve tim``: the twin cell's laser scanner served as a simulated SICK TiM5xx on TCP.

The cell of ``safecobot run idle-cell`` (iiwa 14 holding its home pose, the coworker walking laps
around the table) runs in real time behind a :class:`~safecobot.interfaces.sick.TimServer`: the
server's measurement clock calls :class:`TwinScanSource` once per scan period (1/15 s), which
advances the twin by exactly that much simulated time (67 control cycles at 1 kHz, ~1 ms of
compute) and casts the scanner's 811 (or 271) beams. The device's clock is thus what paces the
twin, as the TiM5xx's own mirror paces its scans; a busy-waiting pacer would spin a core for
nothing between scans. Any TiM5xx client (``TimClient``, sick_scan_xd, sick_tim) can connect.
"""

from __future__ import annotations

import math

from rich.console import Console

from .. import robots
from ..errors import ConfigurationError
from ..interfaces.sick import SourceScan, TimServer
from ..sim import TwinRobot
from ..sim.coworker import Coworker, table_laps
from ..sim.scanner import LaserScanner, ScannerConfig, scanner_mjcf_part
from ._serving import serve_until_stopped

#: Length of the coworker's walking script when serving without --duration [s]; the cell is
#: rebuilt (a pause of about half a second) when it runs out, so the coworker keeps walking.
SCRIPT_LENGTH = 3600.0


class TwinScanSource:
    """Scan source for :class:`~safecobot.interfaces.sick.TimServer`: one twin scan per call.

    Parameters
    ----------
    n_beams : {811, 271}
    seed : int
        Seed of the coworker's sway and the scanner noise.
    script_length : float
        Simulated time the coworker's script covers [s]; afterwards the cell starts over.
    """

    def __init__(self, n_beams: int = 811, seed: int = 0, script_length: float = SCRIPT_LENGTH) -> None:
        if not script_length > 0:
            raise ConfigurationError(f"script_length must be > 0 s, got {script_length}")
        self.config = ScannerConfig(n_beams=n_beams)  # 15 Hz, the default corner mount
        self.seed = int(seed)
        self.script_length = float(script_length)
        self.scans = 0
        self._build()

    def _build(self) -> None:
        coworker = Coworker(script=table_laps(self.script_length), seed=self.seed)
        model = robots.iiwa14("media_flange_electric")
        self.twin = TwinRobot(model, parts=(scanner_mjcf_part(self.config),), coworker=coworker, q0=robots.HOME)
        self.twin.command_joint_positions(robots.HOME)  # hold the pose: the target persists
        self.scanner = LaserScanner(self.twin.mj, self.config, seed=self.seed + self.scans)
        self._end = coworker.duration

    def __call__(self) -> SourceScan:
        """Advance the twin to the scanner's next sample and return that scan (ranges [m], 0 = no echo)."""
        if self.scanner.next_time > self._end:
            self._build()
        dt = self.twin.period
        n = max(1, math.ceil((self.scanner.next_time - self.twin.time()) / dt - 1e-6))
        self.twin.step(n)
        scan = self.scanner.scan(self.twin.data)
        self.scans += 1
        return SourceScan(scan.ranges, None, self.scans)


def serve(
    host: str = "127.0.0.1",
    port: int = 2112,
    beams: int = 811,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
) -> int:
    """Run the simulated TiM5xx until ``duration`` [s] of wall time has passed, or Ctrl-C.

    Returns the number of scans the twin produced.
    """
    console = console or Console()
    if beams not in (811, 271):
        raise ConfigurationError(f"--beams must be 811 (TiM561/571, 0.333 deg) or 271 (TiM551, 1 deg), got {beams}")
    if duration is not None and not duration > 0:
        raise ConfigurationError(f"--duration must be > 0 s, got {duration}")
    source = TwinScanSource(beams, seed, SCRIPT_LENGTH if duration is None else max(duration, 60.0))
    server = TimServer(source, host, port, n_beams=beams, scan_rate_hz=source.config.rate)
    banner = (
        f"TiM5xx simulator listening on {{host}}:{{port}} ({beams} beams, {source.config.rate:g} Hz, "
        "CoLa A and CoLa B); Ctrl-C stops it"
    )
    serve_until_stopped(server, banner, duration, console)
    console.print(
        f"served {source.scans} scans, {server.dropped_telegrams} telegrams dropped for slow clients, "
        f"{server.missed_scans} scan periods missed",
        highlight=False,
        soft_wrap=True,
    )
    return source.scans
