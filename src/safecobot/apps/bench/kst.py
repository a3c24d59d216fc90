"""``safecobot bench kst``: round-trip latency of the KST protocol on loopback.

The simulated server runs as its own process (``safecobot serve kst``, the twin stepped at 1 kHz
in real time), as the robot controller is a separate machine; the client here is
:class:`~safecobot.interfaces.kst.KstClient`. Each case warms up first, then times every
request -> reply round trip with ``perf_counter``:

* ``getJointsPositions`` while idle, back to back;
* DirectServo joint streaming with joint feedback (``jpJP_``, the Robot protocol's ``step()``),
  paced at 1 kHz - the soft real-time use case;
* the same without pacing (the highest rate the pair sustains) and with acknowledge-only ``jp_``;
* a hand-guiding controller's whole cycle through the Robot protocol (joints, wrench, target,
  ``step()``): its cycle time, 1 ms when the pair keeps pace (two round trips: the joints come with
  the previous target's reply);
* the paced stream with the client's TCP_NODELAY off (the server always sets it), and a cycle of
  two writes (a fast ``jf_`` without reply, then a request) with it on and off: Nagle's algorithm
  holds a small segment only while an earlier one is unacknowledged, so strict request-reply does
  not suffer, two writes per cycle do (iiwaPy3 does not set TCP_NODELAY).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from ...interfaces.kst import KstClient
from ..served_device import ServedDevice
from ._report import machine_description, markdown_table, write_section

COMMAND = "safecobot bench kst"


def _stream(c: KstClient, n: int, feedback: str, paced: bool) -> np.ndarray:
    q0 = c.last_target  # go on from the last target (the client refuses a jump)
    if q0 is None:  # not streaming (yet): from where the robot is
        q0 = c.joint_positions()
    rtt = np.empty(n)
    nxt = start = time.perf_counter()
    for k in range(n):
        q = q0.copy()
        q[0] += 0.02 * np.sin(2 * np.pi * 0.5 * (time.perf_counter() - start))  # slow: within any speed limit
        t = time.perf_counter()
        if feedback == "pair":  # two writes per cycle: a fast jf_ (no reply), then a request
            c.send_joint_positions(q, feedback="none")
            c.joint_positions()
        elif feedback == "robot":  # a controller's whole cycle through the Robot protocol; step() paces it
            c.joint_positions()
            c.flange_wrench()
            c.command_joint_positions(q)
            c.step()
            rtt[k] = time.perf_counter() - t
            continue
        else:
            c.send_joint_positions(q, feedback=feedback)
        rtt[k] = time.perf_counter() - t
        if paced:
            nxt += 1e-3
            pause = nxt - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
    return rtt


def _chunk(
    host: str,
    port: int,
    n: int,
    warm: int,
    *,
    servo: bool,
    feedback: str = "joints",
    paced: bool = True,
    nodelay: bool = True,
) -> tuple[np.ndarray, float, int]:
    """One connection: warm up, then time n round trips; (round-trip times, wall time, timeouts)."""
    with KstClient(host, port, timeout=3.0, ack_delay=0.0, nodelay=nodelay) as c:
        if servo:
            # the first flange_wrench() loads the kinematics kernels (from Numba's cache or by compiling):
            # done before the stream, since a pause inside it would make the wall-time target jump, and
            # the client refuses a streamed step faster than the joint speed limits
            c.flange_wrench()
            c.start_joint_servo()
            _stream(c, warm, feedback, paced)
            t0 = time.perf_counter()
            rtt = _stream(c, n, feedback, paced)
            wall = time.perf_counter() - t0
            c.stop_servo()
        else:
            for _ in range(warm):
                c.joint_positions()
            rtt = np.empty(n)
            t0 = time.perf_counter()
            for k in range(n):
                t = time.perf_counter()
                c.joint_positions()
                rtt[k] = time.perf_counter() - t
            wall = time.perf_counter() - t0
        return rtt, wall, c.timeouts


#: The cases: name -> keyword arguments of :func:`_chunk`.
CASES: dict[str, dict[str, Any]] = {
    "getJointsPositions, idle, back to back": dict(servo=False),
    "DirectServo jpJP_ (target + joint feedback), paced 1 kHz": dict(servo=True),
    "DirectServo jpJP_, paced 1 kHz, client TCP_NODELAY off": dict(servo=True, nodelay=False),
    "two writes per cycle (jf_, then getJointsPositions), paced 1 kHz": dict(servo=True, feedback="pair"),
    "two writes per cycle, paced 1 kHz, client TCP_NODELAY off": dict(
        servo=True, feedback="pair", nodelay=False, scale=0.02
    ),  # ~44 ms a cycle: fewer
    "Robot-protocol cycle (joint_positions, flange_wrench, command, step): cycle time, 1 kHz": dict(
        servo=True, feedback="robot", paced=False
    ),
    "DirectServo jpJP_, unpaced": dict(servo=True, paced=False),
    "DirectServo jp_ (acknowledge only), unpaced": dict(servo=True, feedback="ack", paced=False),
}


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    n, warm = (1500, 200) if quick else (10000, 500)
    res: dict = {
        "command": COMMAND + (" --quick" if quick else ""),
        "quick": bool(quick),
        "machine": machine_description(),
    }
    console.print(f"[bold]{res['command']}[/bold] on {res['machine']}")
    load0 = os.getloadavg()[0]
    served = ServedDevice("kst", "--duration", "3600")
    host, port = served.address
    rounds = 3 if quick else 5
    samples: dict[str, list[np.ndarray]] = {name: [] for name in CASES}
    walls = dict.fromkeys(CASES, 0.0)
    lost = dict.fromkeys(CASES, 0)
    try:
        for _ in range(rounds):  # interleaved rounds: every case sees the same machine load
            for name, kw in CASES.items():
                kw = dict(kw)
                scale = kw.pop("scale", 1.0)
                rtt, wall, timeouts = _chunk(
                    host, port, max(20, int(n * scale) // rounds), max(10, int(warm * scale)), **kw
                )
                samples[name].append(rtt)
                walls[name] += wall
                lost[name] += timeouts
    finally:
        served.stop()
    cases: list[dict[str, Any]] = []
    for name in CASES:
        rtt = np.concatenate(samples[name])
        cases.append(
            {
                "case": name,
                "n": int(rtt.size),
                "p50_s": float(np.percentile(rtt, 50)),
                "p99_s": float(np.percentile(rtt, 99)),
                "max_s": float(rtt.max()),
                "rate_hz": rtt.size / walls[name],
                "lost": int(lost[name]),
            }
        )
    res["cases"] = cases
    res["load_average"] = [load0, os.getloadavg()[0]]
    table = Table(title="KST round trip on loopback (server process: twin at 1 kHz)")
    for col in ("case", "requests", "p50", "p99", "max", "rate", "lost"):
        table.add_column(col)
    for c in cases:
        table.add_row(
            c["case"],
            str(c["n"]),
            f"{c['p50_s'] * 1e6:.0f} µs",
            f"{c['p99_s'] * 1e6:.0f} µs",
            f"{c['max_s'] * 1e3:.2f} ms",
            f"{c['rate_hz']:.0f} Hz",
            str(c["lost"]),
        )
    console.print(table)
    write_section(markdown, "kst", markdown_body(res))
    return res


def markdown_body(res: dict) -> str:
    rows = [
        [
            c["case"],
            str(c["n"]),
            f"{c['p50_s'] * 1e6:.0f} µs",
            f"{c['p99_s'] * 1e6:.0f} µs",
            f"{c['max_s'] * 1e3:.2f} ms",
            f"{c['rate_hz']:.0f} Hz",
            str(c["lost"]),
        ]
        for c in res["cases"]
    ]
    return "\n".join(
        [
            "## KST protocol (client <-> simulated Sunrise server)",
            "",
            f"Command: `{res['command']}`. Machine: {res['machine']}; 1-minute load average "
            f"{res['load_average'][0]:.2f} before and {res['load_average'][1]:.2f} after the run.",
            "",
            "Round-trip time of one request -> reply on loopback, `KstClient` in the benchmark process, the"
            " simulated server (`safecobot serve kst`: the twin stepped at 1 kHz in real time, its reader,"
            " main and control threads) in another process. Interleaved rounds (a new connection and a"
            " warm-up each), percentiles over all requests of a case; `lost` counts requests that"
            " timed out (3 s). The paced rows are the soft real-time use case (one DirectServo target with"
            " joint feedback per millisecond, what the Robot protocol's `step()` sends); the Robot-protocol row"
            " times a controller's whole cycle instead (joint positions, from the previous reply; the flange"
            " wrench, one round trip for the external torques; the target; `step()`, which waits for the"
            " next millisecond), so 1 ms is keeping pace. A real cabinet adds"
            " the Ethernet link and the Sunrise scheduling; the KST tutorials report about 260 Hz full duplex"
            " on Windows. TCP_NODELAY makes no difference to strict request -> reply (Nagle's algorithm holds a"
            " segment only while an earlier one is unacknowledged); with two writes per cycle it does. Both ends are"
            " Python: the tail (p99, max) is the time a thread waits for the"
            " interpreter lock or the CPU, so it grows with the machine's load; the median is the protocol's cost.",
            "",
            markdown_table(["case", "requests", "p50", "p99", "max", "achieved rate", "lost"], rows),
        ]
    )


__all__ = ["run", "markdown_body"]
