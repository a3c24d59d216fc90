"""``safecobot bench cell``: the cell loop on the twin, the Python loop against the compiled loop.

Target: thesis test 3 (``safecobot run assembly``: the door-card cell, 32 s, the full laser and
IMU perception and the ground truth at 100 Hz) runs at least 20x faster than real time on one core
with the compiled loop (:class:`safecobot.cell.fast.CompiledCellLoop`). Measured here in one
process, alternating: the same cell, spec and seed run by the Python loop (``CellLoop.run``, one
``cycle()`` per millisecond) and by the compiled loop, after a warm-up run of each (Numba's cache
loaded); the real-time factor is simulated time over the loop's wall time (what metrics.json
reports; building the cell, the report and rendering are outside it). Each pair of runs is also
checked to give identical records. Beside it, the cost of the parts that stay in Python between
compiled chunks, per call on the same cell.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from ...cell.build import cell_metrics, open_cell
from ...cell.fast import compiled_path_refusal
from ...cell.sources import ImuSample, ScanSample
from ..scenarios import assembly
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench cell"
TARGET_RTF = 20.0
SEED = 0


def _run(spec, compiled: bool) -> tuple[float, dict, dict]:
    """One run of ``spec``: (real-time factor, metrics, record columns)."""
    with open_cell(spec, seed=SEED, snapshots=0) as cell:
        loop = cell.loop
        loop.compiled = compiled  # type: ignore[attr-defined]
        if compiled and compiled_path_refusal(loop):
            raise RuntimeError(f"the compiled loop cannot run this cell: {compiled_path_refusal(loop)}")
        loop.run(spec.duration)
        m = cell_metrics(cell)
        return m["real_time_factor"], m, loop.record.as_dict()


def _identical(a: dict, b: dict) -> bool:
    """Every record column but the measured controller time equal (NaN where NaN)."""
    return all(np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f") for k in a if k != "control_us")


def _parts(duration: float) -> dict[str, float]:
    """Per-call seconds of the Python between the compiled chunks, on the assembly cell with the coworker near."""
    spec = assembly.task(duration)
    with open_cell(spec, seed=SEED, snapshots=0) as cell:
        loop = cell.loop
        loop.run(min(duration, 12.5))  # calibrated, the coworker walking up
        per, world, truth, task = loop.perception, cell.world, cell.truth, loop.task
        assert world is not None and truth is not None and task is not None  # the twin's assembly cell
        scanner, imus, twin, scans = world.scanner, world.imus, world.twin, loop.scans
        imu = imus.read(twin.data)
        ranges = scanner.scan(twin.data).ranges
        t = [twin.time()]

        def imu_tick() -> None:  # what one 100 Hz IMU reading costs the loop (fusion, estimate, controller table)
            t[0] += 0.01
            per.on_imus(ImuSample(imu.quat_wxyz, t[0], t[0], t[0], 0))

        def laser() -> None:  # one scan through the laser pipeline and into the fusion
            t[0] += 1.0 / 15.0
            per.on_scan(ScanSample(ranges, t[0], t[0], t[0], 0))

        return compare(
            {
                "ImuSet.read (the twin's five IMUs)": lambda: imus.read(twin.data),
                "IMU reading into the perception (fusion update, estimate, table)": imu_tick,
                "LaserScanner.scan (811 beams)": lambda: scanner.scan(twin.data),
                "scan into the perception (laser pipeline, fusion)": laser,
                "TaskStateMachine.step (from Python)": lambda: task.step(loop.period, loop.controller.info),
                "ground truth per tick (TwinTruth)": lambda: truth(loop),
                "scan source poll, not due (per chunk)": lambda: scans.poll(twin.time()),
            },
            rounds=5,
        )


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    duration = 6.0 if quick else 32.0
    repeats = 1 if quick else 3
    spec = assembly.task(duration)
    warm = assembly.task(2.0)
    for compiled in (False, True):  # Numba's cache loaded, first calls done
        _run(warm, compiled)
    python, fast, same = [], [], []
    metrics = {}
    for _ in range(repeats):
        rp, _, rec_p = _run(spec, False)
        rc, mc, rec_c = _run(spec, True)
        python.append(rp)
        fast.append(rc)
        same.append(_identical(rec_p, rec_c))
        metrics = mc
    rtf_py, rtf_fast = float(np.median(python)), float(np.median(fast))
    ratio = rtf_fast / rtf_py
    met = rtf_fast >= TARGET_RTF
    parts = _parts(duration)
    table = Table(title=f"assembly cell, {duration:g} s simulated: real-time factor")
    for col in ("loop", "runs", "median"):
        table.add_column(col)
    table.add_row("Python loop", ", ".join(f"{r:.1f}x" for r in python), f"{rtf_py:.1f}x")
    table.add_row("compiled loop", ", ".join(f"{r:.1f}x" for r in fast), f"{rtf_fast:.1f}x")
    console.print(table)
    console.print(
        f"compiled / Python {ratio:.1f}x; records identical in {sum(same)} of {len(same)} pairs; target >= "
        f"{TARGET_RTF:g}x real time: {'met' if met else 'MISSED'}"
    )
    parts_table = Table(title="Python between the compiled chunks: cost per call")
    for col in ("part", "time per call"):
        parts_table.add_column(col)
    for k, v in parts.items():
        parts_table.add_row(k, fmt_time(v))
    console.print(parts_table)
    t_sim = f"{duration:g} s"
    body = "\n".join(
        [
            "## Cell loop (the thesis system's closed loop on the twin)",
            "",
            f"Command: `{COMMAND}{' --quick' if quick else ''}`. Machine: {machine_description()}.",
            "",
            f"Cell: thesis test 3 (`safecobot run assembly`, {t_sim} simulated, seed {SEED}): the iiwa 14 on its"
            " table with the door card, the coworker walking up and placing a sticker, the laser scanner (811 beams,"
            " 15 Hz) and five IMUs (100 Hz) through the whole perception (laser pipeline, IMU calibration and"
            " fusion), the task state machine (Alg. 3.4), the avoidance controller (sec. 3.3.5) and the ground truth"
            " at 100 Hz, 1 kHz control, one core. The Python loop runs one `CellLoop.cycle()` per millisecond; the"
            " compiled loop runs the cycles between two events (a sample due, a staleness change, an observer tick)"
            " in one Numba call and the perception in Python between them. Runs alternate, after a warm-up of each;"
            " real-time factor = simulated time / the loop's wall time (building the cell and writing the report"
            " excluded).",
            "",
            markdown_table(
                ["loop", "real-time factor (runs)", "median"],
                [
                    ["Python loop", ", ".join(f"{r:.1f}x" for r in python), f"{rtf_py:.1f}x"],
                    ["compiled loop", ", ".join(f"{r:.1f}x" for r in fast), f"{rtf_fast:.1f}x"],
                ],
            ),
            "",
            f"Ratio compiled / Python: **{ratio:.1f}x**. The two loops' per-cycle records (every column but the"
            f" measured controller time) were identical in {sum(same)} of {len(same)} pairs of runs"
            " (tests/cell/test_fast.py checks it bit for bit).",
            "",
            markdown_table(
                ["target", "measured", "verdict"],
                [
                    [
                        f"assembly with the full perception >= {TARGET_RTF:g}x real time on one core",
                        f"{rtf_fast:.1f}x (median of {repeats})",
                        "met" if met else "**MISSED**",
                    ]
                ],
            ),
            "",
            "What stays in Python between the compiled chunks, per call (medians of interleaved rounds on the same"
            " cell, the coworker near the robot):",
            "",
            markdown_table(["part", "time per call"], [[k, fmt_time(v)] for k, v in parts.items()]),
        ]
    )
    write_section(markdown, "cell", body)
    return {
        "duration_s": duration,
        "real_time_factor_python": python,
        "real_time_factor_compiled": fast,
        "median_python": rtf_py,
        "median_compiled": rtf_fast,
        "ratio": ratio,
        "records_identical": same,
        "target_met": met,
        "parts_s": parts,
        "metrics": {k: v for k, v in metrics.items() if not isinstance(v, dict)},
    }
