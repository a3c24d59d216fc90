"""What every server of the command line does alike: refuse a port in use, run until stopped.

``safecobot serve tim|kst|cell`` and ``safecobot view`` all refuse a port that is in use (one line,
exit code 2) instead of moving to another one, and take port 0 for any free port, whose number they
print in a banner ``... listening on HOST:PORT ...`` (one per server; ``serve cell`` prints two, the
KST server's and the TiM's, and then a line saying it is serving).
"""

from __future__ import annotations

import socket
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ConfigurationError

if TYPE_CHECKING:
    from rich.console import Console


def check_port_free(host: str, port: int) -> None:
    """Raise ConfigurationError if nothing can listen on ``host:port`` now (port 0 is always free).

    Binds a throwaway socket the way the servers do (``SO_REUSEADDR``, so a port whose last
    connection is still in TIME_WAIT counts as free, as it does for them).
    """
    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise ConfigurationError(f"--host {host!r} cannot be listened on: {exc.strerror}") from None
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(address)
        except OSError as exc:
            raise ConfigurationError(
                f"--port {port}: cannot listen on {host}:{port} ({exc.strerror or exc}); choose another port, "
                "or --port 0 for any free one"
            ) from None


def serve_until_stopped(server, banner: str, duration: float | None, console: Console) -> None:
    """Start ``server``, print ``banner`` with its address, run until ``duration`` [s] or Ctrl-C, stop it."""
    server.start()
    h, p = server.address
    console.print(banner.format(host=h, port=p), highlight=False, soft_wrap=True)
    console.file.flush()  # whoever waits for this line (a test, a script) reads a pipe
    t0 = time.monotonic()
    try:
        while server.running and (duration is None or time.monotonic() - t0 < duration):
            time.sleep(0.1)
    except KeyboardInterrupt:
        console.print("stopping (Ctrl-C)")
    finally:
        server.stop()


#: The line ``serve cell`` prints once both servers listen (what a test or script waits for).
CELL_READY = "serving in real time"
#: The line ``serve cell`` prints when the first motion command starts the world.
WORLD_STARTED = "the world started"


def serve_cell_until_stopped(server, out: Path, duration: float | None, console: Console) -> dict:
    """Start a :class:`~safecobot.cell.serve.CellServer`, print its addresses, run until ``duration``
    [s] or Ctrl-C, stop it and write its ground truth to ``out``/metrics.json; returns the metrics."""
    server.start()
    spec = server.spec
    (kh, kp), (th, tp) = server.addresses["kst"], server.addresses["tim"]
    cfg = server.world.scan_config
    lines = [
        f"KST server simulator listening on {kh}:{kp} (cell {spec.name}: {server.world.model.name}, 1 kHz world)",
        f"TiM5xx simulator listening on {th}:{tp} ({spec.scanner.model}, {cfg.n_beams} beams, {cfg.rate:g} Hz, "
        "CoLa A and CoLa B)",
    ]
    if "imu" in server.addresses:
        ih, ip = server.addresses["imu"]
        lines.append(f"IMU stream to {ih}:{ip} ({len(server.world.imus.names)} IMUs, UDP, from the world's start)")
    lines.append(
        f"cell {spec.name}: {CELL_READY}; the world starts at the first motion command; Ctrl-C stops it and "
        f"writes {out / 'metrics.json'}"
    )
    for line in lines:
        console.print(line, highlight=False, soft_wrap=True)
    console.file.flush()
    t0 = time.monotonic()
    announced = False
    try:
        while server.running and (duration is None or time.monotonic() - t0 < duration):
            if server.started and not announced:
                console.print(f"cell {spec.name}: {WORLD_STARTED} (first motion command)", highlight=False)
                console.file.flush()
                announced = True
            time.sleep(0.05)
    except KeyboardInterrupt:
        console.print("stopping (Ctrl-C)")
    finally:
        server.stop()
        path = server.write_metrics(out)
    m = server.metrics()
    d = m["min_true_distance_m"]
    console.print(
        f"cell {spec.name}: {m['simulated_s']:.1f} s of world time in {m['wall_time_s']:.1f} s, min true distance "
        + ("- (the world never started)" if d is None else f"{d * 100:.1f} cm")
        + f", contact {m['contact']}, contact while moving {m['contact_while_moving']}; "
        f"{m['kst_sessions']} KST sessions, {m['scans_published']} scans, {m['imu_readings']} IMU readings, "
        f"{m['control_cycles_late']} control cycles late; wrote {path}",
        highlight=False,
        soft_wrap=True,
    )
    console.file.flush()
    return m


__all__ = ["CELL_READY", "WORLD_STARTED", "check_port_free", "serve_cell_until_stopped", "serve_until_stopped"]
