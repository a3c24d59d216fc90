"""``safecobot bench twin``: the cost of each part of the simulated cell and its real-time factor.

Target: the cell with coworker and all sensors runs at least 50x faster than real time at 1 kHz
control. Measured here: per-call times of the pieces and of what they replaced, side by
side, and the real-time factor of the idle-cell scenario (median of three runs; rendering and
the ground-truth metrics computed after the run are excluded).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import mujoco  # after safecobot.apps.cli chose the GL backend (prefer_headless_gl)
import numpy as np
from rich.console import Console
from rich.table import Table

from ... import robots
from ...sim import Coworker, ImuSet, LaserScanner, ScannerConfig, TwinRobot, load_cell, scanner_mjcf_part
from ...sim.coworker import table_laps
from ..scenarios import idle_cell
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench twin"
TARGET_RTF = 50.0
REPEATS = 3
STEP_DEFAULT = "mj_step, cell as MuJoCo builds it (broad phase, gravcomp)"
STEP_TWIN = "mj_step, twin's cell (contact pairs, own gravity compensation)"


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    model = robots.iiwa14("media_flange_electric")
    cw = Coworker(script=table_laps(30.0), seed=0)
    cfg811, cfg271 = ScannerConfig(), ScannerConfig(n_beams=271)
    twin = TwinRobot(model, parts=(scanner_mjcf_part(cfg811),), coworker=cw, q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    twin.step(3000)  # the coworker is walking
    mj, data = twin.mj, twin.data
    # The same cell as MuJoCo builds it by default: broad phase and MuJoCo's gravcomp pass.
    mj0, d0 = load_cell(model, parts=(cw.mjcf_part(), scanner_mjcf_part(cfg811)), explicit_pairs=False)
    d0.qpos[: model.n] = d0.ctrl[:] = robots.HOME
    cw.apply(d0, 3.0)
    mujoco.mj_forward(mj0, d0)
    s811, s271 = LaserScanner(mj, cfg811), LaserScanner(mj, cfg271)
    imus = ImuSet(mj)
    log = np.empty((10, mj.nsensordata))
    parts = compare(
        {
            STEP_DEFAULT: lambda: mujoco.mj_step(mj0, d0),
            STEP_TWIN: lambda: mujoco.mj_step(mj, data),
            "TwinRobot.step(): one cycle from Python": twin.step,
            "TwinRobot.step(10), per cycle": lambda: twin.step(10),
            "TwinRobot.step(10, sensor_log), per cycle": lambda: twin.step(10, sensor_log=log),
            "Coworker.apply from Python (mocap update)": lambda: cw.apply(d0, 3.0),
            "mj_multiRay, 811 beams (MuJoCo)": lambda: s811._cast_multiray(data),
            "LaserScanner.cast, 811 beams (ray fan)": lambda: s811.cast(data),
            "LaserScanner.scan, 811 beams (cast + noise)": lambda: s811.scan(data),
            "mj_multiRay, 271 beams (MuJoCo)": lambda: s271._cast_multiray(data),
            "LaserScanner.scan, 271 beams": lambda: s271.scan(data),
            "ImuSet.read (5 IMUs)": lambda: imus.read(data),
        },
        rounds=5 if quick else 20,
    )
    for k in ("TwinRobot.step(10), per cycle", "TwinRobot.step(10, sensor_log), per cycle"):
        parts[k] /= 10
    duration = 5.0 if quick else 30.0
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(REPEATS):
            runs.append(idle_cell.run(Path(tmp) / str(i), seed=0, duration=duration, console=console))
    rtfs = sorted(r["real_time_factor"] for r in runs)
    rtf = float(np.median(rtfs))
    scenario = runs[0]
    met = rtf >= TARGET_RTF
    table = Table(title="Simulated cell: cost per call")
    for col in ("part", "time per call"):
        table.add_column(col)
    for k, v in parts.items():
        table.add_row(k, fmt_time(v))
    console.print(table)
    console.print(
        f"idle-cell real-time factor {rtf:.1f}x, median of {', '.join(f'{r:.1f}' for r in rtfs)} "
        f"(target >= {TARGET_RTF:g}x: {'met' if met else 'MISSED'})"
    )
    per_cycle = parts["TwinRobot.step(10, sensor_log), per cycle"]
    body = "\n".join(
        [
            "## Twin (digital twin of the cell)",
            "",
            f"Command: `{COMMAND}{' --quick' if quick else ''}`. Machine: {machine_description()},"
            f" MuJoCo {mujoco.__version__}.",
            "",
            "Cell: iiwa 14 with electric media flange on its table, the coworker (7 capsules on mocap bodies) walking"
            " laps, the laser scanner (811 beams, 15 Hz), five IMUs (100 Hz), the TCP accelerometer (1 kHz)."
            " Physics and control at 1 kHz. Per-call medians of interleaved rounds:",
            "",
            markdown_table(["part", "time per call"], [[k, fmt_time(v)] for k, v in parts.items()]),
            "",
            f"Ratios: the twin's cell steps {parts[STEP_DEFAULT] / parts[STEP_TWIN]:.2f}x"
            " faster than the default MuJoCo build of the same cell; the ray fan casts 811 beams"
            f" {parts['mj_multiRay, 811 beams (MuJoCo)'] / parts['LaserScanner.cast, 811 beams (ray fan)']:.0f}x"
            " faster than"
            f" mj_multiRay with identical ranges; a compiled cycle costs {per_cycle * 1e6:.1f} µs against"
            f" {parts['TwinRobot.step(): one cycle from Python'] * 1e6:.1f} µs for a cycle called from Python.",
            "",
            markdown_table(
                ["target", "measured", "verdict"],
                [
                    [
                        f"idle cell with coworker and all sensors >= {TARGET_RTF:g}x real time at 1 kHz",
                        f"{rtf:.1f}x, median of {REPEATS} runs of {duration:g} s"
                        f" ({', '.join(f'{r:.1f}x' for r in rtfs)};"
                        f" {scenario['missed_deadlines']} stretches over their real time)",
                        "met" if met else "**MISSED**",
                    ]
                ],
            ),
            "",
            f"The compiled cycle with 1 kHz sensor logging bounds the factor at about {1.0 / per_cycle / 1000:.0f}x;"
            " the scanner, the IMUs and the loop between sensor samples take the rest.",
        ]
    )
    write_section(markdown, "twin", body)
    return {
        "parts_s": parts,
        "real_time_factor": rtf,
        "real_time_factors": rtfs,
        "target_met": met,
        "scenario": scenario,
    }
