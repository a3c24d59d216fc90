"""Talk to a (simulated) SICK TiM5xx over TCP: device info, one polled scan, a few streamed scans.

Starts a :class:`~safecobot.interfaces.sick.TimServer` on a free loopback port, fed by a synthetic
scene (two legs walking past at about 2 m in front of the scanner, a wall 6 m away on the right),
then uses :class:`~safecobot.interfaces.sick.TimClient` exactly as against a real device, once in
CoLa A and once in CoLa B. Pass ``--twin`` to feed the server from the MuJoCo twin cell instead
(what ``safecobot serve tim`` runs), or ``--host 192.168.0.1`` to skip the simulator and read a real
TiM5xx. Runs in a few seconds.

The TiM5xx is a measuring scanner, not a safety device.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from safecobot.interfaces.sick import Dialect, ScanDataConfig, SourceScan, TimClient, TimServer

ANGLES = np.deg2rad(np.linspace(-135.0, 135.0, 811))  # ROS convention: x forward, CCW


class WalkingLegs:
    """Two 6.5 cm legs walking along y at x = 2 m (scanner frame), 1 m/s, and a wall at y = -6 m."""

    def __init__(self, rate_hz: float = 15.0) -> None:
        self.dt = 1.0 / rate_hz
        self.k = 0
        self.rng = np.random.default_rng(0)

    def __call__(self) -> SourceScan:
        self.k += 1
        t = self.k * self.dt
        y = -1.5 + (t % 3.0)  # walk from y = -1.5 m to +1.5 m, then again
        swing = 0.15 * math.sin(2 * math.pi * 0.9 * t)  # the legs pass each other
        r = np.zeros_like(ANGLES)
        with np.errstate(divide="ignore"):
            wall = np.where(np.sin(ANGLES) < -1e-3, -6.0 / np.sin(ANGLES), 0.0)
        r[(wall > 0) & (wall < 8)] = wall[(wall > 0) & (wall < 8)]
        for cx, cy in ((2.0 + swing, y + 0.1), (2.0 - swing, y - 0.1)):
            hit = _circle(cx, cy, 0.065)
            r = np.where((hit > 0) & ((r == 0) | (hit < r)), hit, r)  # a leg in front hides the wall
        noisy = np.where(r > 0, r + self.rng.normal(0.0, 0.02, r.size), 0.0)
        return SourceScan(np.clip(noisy, 0.0, 8.0), None, self.k)


def _circle(cx: float, cy: float, radius: float) -> np.ndarray:
    """Range along each beam to a circle (0 where the beam misses it)."""
    d = np.column_stack((np.cos(ANGLES), np.sin(ANGLES)))
    b = d @ np.array([cx, cy])
    disc = b * b - (cx * cx + cy * cy - radius * radius)
    hit = (disc >= 0) & (b > 0)
    return np.where(hit, b - np.sqrt(np.where(hit, disc, 0.0)), 0.0)


def describe(scan) -> str:
    near = scan.ranges_m[scan.valid]
    closest = int(np.argmin(np.where(scan.valid, scan.ranges_m, np.inf)))
    t = scan.time_since_startup_us / 1e6
    return (
        f"scan {scan.scan_counter:5d} (telegram {scan.telegram_counter:3d}, t = {t:6.3f} s): "
        f"{near.size:3d} echoes, closest {scan.ranges_m[closest]:.3f} m at "
        f"{math.degrees(scan.angles_rad[closest]):+7.2f} deg"
    )


def session(host: str, port: int, dialect: Dialect, n: int) -> None:
    with TimClient(host, port, dialect=dialect, timeout=2.0) as tim:
        info = tim.device_info()
        print(
            f"[CoLa {dialect.value}] {info.device_type} firmware {info.firmware_version}, serial "
            f"{info.serial_number}, state {info.device_state}"
        )
        tim.login()  # SetAccessMode 3 F4724744
        tim.set_scan_config(ScanDataConfig(remission=1, time=1))  # RSSI (8 bit) and the time block
        tim.run()
        scan = tim.poll()  # sRN LMDscandata
        print(
            f"  polled: {describe(scan)}; {scan.frequency_hz:g} Hz, "
            f"{math.degrees(scan.angles_rad[0]):.1f} .. {math.degrees(scan.angles_rad[-1]):.1f} deg, "
            f"RSSI {scan.rssi_bits} bit, device clock {scan.time.to_datetime():%H:%M:%S}"
        )
        tim.start_stream()  # sEN LMDscandata 1
        for scan in tim.scans(count=n):
            print("  stream:", describe(scan))
        tim.stop_stream()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", help="a real TiM5xx (e.g. 192.168.0.1); default: start a simulator here")
    ap.add_argument("--port", type=int, default=2112)
    ap.add_argument("--twin", action="store_true", help="feed the simulator from the MuJoCo twin cell")
    ap.add_argument("--scans", type=int, default=5, help="streamed scans to print per dialect")
    args = ap.parse_args()
    if args.host:
        session(args.host, args.port, Dialect.COLA_A, args.scans)
        return
    if args.twin:
        from safecobot.apps.tim_device import TwinScanSource

        source = TwinScanSource(811, seed=0)
    else:
        source = WalkingLegs()
    with TimServer(source, port=0) as server:  # port 0: a free port
        host, port = server.address
        print(f"simulated TiM5xx on {host}:{port} ({'twin cell' if args.twin else 'synthetic legs'})")
        for dialect in (Dialect.COLA_A, Dialect.COLA_B):
            session(host, port, dialect, args.scans)


if __name__ == "__main__":
    main()
