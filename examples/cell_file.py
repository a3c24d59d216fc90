"""A cell file: load a packaged cell, change it, check it, run it briefly on the twin and print its metrics.

``assembly.toml`` is thesis test 3 (the door-card cell) as shipped in the package; every key is
described in docs/cell.md. Here its duration is cut to 6 s, the changed cell is written out as TOML
and read back (the same checks as ``safecobot cell check``), described in one paragraph, and run
headless through the cell runtime (perception, Alg. 3.4, the avoidance controller) on the twin.
The same file runs with ``safecobot cell run assembly``, or on real devices with
``--robot kst://... --scanner tim://... --imus udp://...``. About 5 s once the kernels are compiled.
"""

import tempfile
from dataclasses import replace
from pathlib import Path

from safecobot.cell import files
from safecobot.cell.build import cell_metrics, open_cell


def main() -> None:
    spec = replace(files.packaged("assembly"), duration=6.0)  # s: calibration, then the approach to the card
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "short-assembly.toml"
        path.write_text(files.dump_cell(spec))
        checked = files.load_cell_file(path)  # every table and key checked again
    assert checked == spec
    print(files.describe_cell(checked))
    with open_cell(checked, seed=0, snapshots=0) as cell:  # headless: no renderer
        cell.loop.run(checked.duration)
        m = cell_metrics(cell)
    print(
        f"{checked.name}, {m['simulated_s']:.1f} s simulated: closest approach {100 * m['min_true_distance_m']:.1f} cm"
        f" (perceived {100 * m['min_perceived_distance_m']:.1f} cm), contact {m['contact']},"
        f" TCP speed max {m['tcp_speed_max_mps']:.2f} m/s, control step p50 {m['control_step_us_p50']:.1f} µs,"
        f" cycle p99 {m['cycle_period_ms_p99']:.2f} ms, {m['real_time_factor']:.1f}x real time"
    )


if __name__ == "__main__":
    main()
