"""``safecobot bench twin``: the cost of each part of the simulated cell and its real-time factor.

Issue 4's target: the cell with coworker and all sensors runs at least 50x faster than real time
at 1 kHz control. Measured here: per-call times of the pieces, side by side, and the real-time
factor of the idle-cell scenario (rendering excluded).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import mujoco
from rich.console import Console
from rich.table import Table

from ... import robots
from ...sim import Coworker, ImuSet, LaserScanner, ScannerConfig, TwinRobot, scanner_mjcf_part
from ..scenarios import idle_cell
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench twin"
TARGET_RTF = 50.0


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    model = robots.iiwa14("media_flange_electric")
    cw = Coworker(script=idle_cell.coworker_script(30.0), seed=0)
    cfg811, cfg271 = ScannerConfig(), ScannerConfig(n_beams=271)
    twin = TwinRobot(model, parts=(cw.mjcf_part(), scanner_mjcf_part(cfg811)), hooks=(cw.apply,), q0=robots.HOME)
    twin.command_joint_positions(robots.HOME)
    for _ in range(200):
        twin.step()
    s811, s271 = LaserScanner(twin.mj, cfg811), LaserScanner(twin.mj, cfg271)
    imus = ImuSet(twin.mj)
    mj, data = twin.mj, twin.data
    parts = compare({
        "mujoco.mj_step (cell with coworker)": lambda: mujoco.mj_step(mj, data),
        "TwinRobot.step (servo + coworker + mj_step)": twin.step,
        "Coworker.apply (mocap update)": lambda: cw.apply(data, 3.0),
        "LaserScanner.scan, 811 beams": lambda: s811.scan(data),
        "LaserScanner.scan, 271 beams": lambda: s271.scan(data),
        "ImuSet.read (5 IMUs)": lambda: imus.read(data),
    }, rounds=5 if quick else 20)
    duration = 5.0 if quick else 30.0
    with tempfile.TemporaryDirectory() as tmp:
        scenario = idle_cell.run(Path(tmp), seed=0, duration=duration, console=console)
    per_second = {  # cost of one simulated second at the scenario's rates [s]
        "physics + servo + coworker at 1 kHz": 1000 * parts["TwinRobot.step (servo + coworker + mj_step)"],
        "scanner, 811 beams at 15 Hz": 15 * parts["LaserScanner.scan, 811 beams"],
        "IMUs at 100 Hz": 100 * parts["ImuSet.read (5 IMUs)"],
    }
    rtf = scenario["real_time_factor"]
    met = rtf >= TARGET_RTF
    table = Table(title="Simulated cell: cost per call")
    for col in ("part", "time per call"):
        table.add_column(col)
    for k, v in parts.items():
        table.add_row(k, fmt_time(v))
    console.print(table)
    console.print(f"idle-cell real-time factor {rtf:.1f}x (target >= {TARGET_RTF:g}x: {'met' if met else 'MISSED'})")
    body = "\n".join([
        "## Twin (digital twin of the cell)",
        "",
        f"Command: `{COMMAND}{' --quick' if quick else ''}`. Machine: {machine_description()}, MuJoCo {mujoco.__version__}.",
        "",
        "Cell: iiwa 14 with electric media flange on its table, the coworker (7 capsules on mocap bodies) walking"
        " laps, the laser scanner, five IMUs. Physics and control at 1 kHz.",
        "",
        markdown_table(["part", "time per call"], [[k, fmt_time(v)] for k, v in parts.items()]),
        "",
        "Cost of one simulated second at the scenario's rates: "
        + "; ".join(f"{k} {fmt_time(v)}" for k, v in per_second.items()) + ".",
        "",
        markdown_table(["target (issue 4)", "measured", "verdict"],
                       [[f"idle cell with coworker and all sensors >= {TARGET_RTF:g}x real time at 1 kHz",
                         f"{rtf:.1f}x over {duration:g} s ({scenario['missed_deadlines']} cycles over 1 ms)",
                         "met" if met else "**MISSED**"]]),
        "",
        "Physics alone (`mj_step` of this cell) bounds the factor at about "
        f"{1.0 / parts['mujoco.mj_step (cell with coworker)'] / 1000:.0f}x; the per-cycle Python work of the"
        " servo, the coworker update and the sensor schedule takes the rest.",
    ])
    write_section(markdown, "twin", body)
    return {"parts_s": parts, "per_simulated_second_s": per_second, "real_time_factor": rtf, "target_met": met,
            "scenario": scenario}
