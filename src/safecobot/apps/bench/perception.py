"""``safecobot bench perception``: the laser people detector's cost per scan on twin scans.

Target: ``LaserPipeline.process`` on one 811-beam scan in under 200 µs on the 2-core
benchmark machine. Scans are recorded first on the twin (the iiwa cell, the TiM-like scanner at
the table corner, 20 mm noise), then replayed through the pipeline after a warm-up (Numba compile
or cache load, one pass over the scans); the timing is the median over interleaved rounds of
``_timing.compare``. The walking scenes walk whole laps of a closed path, so a replay that wraps
around does not jump. Also measured: the two compiled stages on their own (filters to leg candidates, tracking),
so the rest is the Python around them; the leg-centre methods side by side; and, as a sanity
check, the torso RMS error against the coworker's ground truth in each scene.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from ... import robots
from ...perception.laser import LaserConfig, LaserPipeline
from ...perception.laser import people as _people
from ...perception.laser import pipeline as _pl
from ...sim import Box, CellLayout, Coworker, LaserScanner, ScannerConfig, Stand, TwinRobot, Walk, scanner_mjcf_part
from ...sim.coworker import BODY_NAMES
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench perception"
TARGET_S = 200e-6
SCANNER = ScannerConfig()


def four_legs(x0: float, x1: float, y0: float, y1: float, half: float, height: float, name: str) -> tuple:
    """Four square posts (half width ``half``, ``height`` tall) at the corners of [x0, x1] x [y0, y1]."""
    return tuple(
        Box((x, y, 0.5 * height), (half, half, 0.5 * height), f"{name}_{i + 1}")
        for i, (x, y) in enumerate(((x0, y0), (x1, y0), (x0, y1), (x1, y1)))
    )


#: Furniture at leg height: a table with 7 cm legs, a chair with 4 cm legs, a 10 cm pipe.
FURNITURE = (
    *four_legs(1.80, 2.40, 2.40, 2.90, 0.035, 0.72, "table_leg"),
    *four_legs(2.60, 3.00, 1.45, 1.85, 0.02, 0.44, "chair_leg"),
    Box((0.80, 2.80, 0.50), (0.05, 0.05, 0.50), "pipe"),
)


def at_range(distance: float, bearing_deg: float) -> tuple[float, float]:
    """World xy ``distance`` m from the scanner at ``bearing_deg`` from its middle beam."""
    a = SCANNER.yaw + math.radians(bearing_deg)
    return (SCANNER.position[0] + distance * math.cos(a), SCANNER.position[1] + distance * math.sin(a))


def loop(distance: float, bearing_deg: float, radius: float, laps: int) -> tuple[tuple, tuple, float]:
    """(script, start, lap time [s]) of walking laps at 1 m/s round a 12-gon of ``radius`` [m]
    centred ``distance`` m from the scanner at ``bearing_deg`` (closed, so a replay that wraps
    around after whole laps does not jump; no about-turns)."""
    cx, cy = at_range(distance, bearing_deg)
    pts = [(cx + radius * math.cos(a), cy + radius * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 13)]
    heading = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
    lap = sum(math.dist(p, q) for p, q in itertools.pairwise(pts))
    return tuple(Walk(tuple(pts[1:]), speed=1.0) for _ in range(laps)), (pts[0][0], pts[0][1], heading), lap


class _SecondCoworker:
    """A further coworker: a renamed copy of its MJCF part, moved by a twin hook."""

    def __init__(self, cw: Coworker, prefix: str = "human2_") -> None:
        import mujoco

        self._mujoco, self.cw, self.prefix = mujoco, cw, prefix
        self.names = [prefix + n[len("human_") :] for n in BODY_NAMES]
        self.ids: list[int] | None = None

    def part(self):
        from ...sim import MjcfPart

        xml = self.cw.mjcf_part().worldbody.replace('name="human_', f'name="{self.prefix}')
        return MjcfPart(worldbody=xml.replace('name="imu_', f'name="{self.prefix}imu_'))

    def apply(self, data, t: float) -> None:
        from ...kinematics.rotations import quaternion_wxyz_from_matrix

        if self.ids is None:
            m, mj = data.model, self._mujoco
            self.ids = [int(m.body_mocapid[mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, n)]) for n in self.names]
        start, end, _ = self.cw.capsules(t)
        frames = self.cw.frames(t)
        for k, i in enumerate(self.ids):
            data.mocap_pos[i] = 0.5 * (start[k] + end[k])
            data.mocap_quat[i] = quaternion_wxyz_from_matrix(frames[k])


def record(scripts, starts, duration: float, obstacles=(), seed: int = 1):
    """Scans (k, n), their times and the true torso xy (k, m, 2) in the base frame."""
    layout = CellLayout(obstacles=tuple(obstacles))
    cws = [Coworker(script=s, seed=i, start=st) for i, (s, st) in enumerate(zip(scripts, starts))]
    extra = [_SecondCoworker(cw, f"human{i + 2}_") for i, cw in enumerate(cws[1:])]
    twin = TwinRobot(
        robots.iiwa14(),
        layout,
        parts=(scanner_mjcf_part(SCANNER), *[e.part() for e in extra]),
        coworker=cws[0] if cws else None,
        hooks=tuple(e.apply for e in extra),
        q0=robots.HOME,
    )
    twin.command_joint_positions(robots.HOME)
    scanner = LaserScanner(twin.mj, SCANNER, seed=seed)
    base = layout.robot_base()[:2]
    ranges, times, truth = [], [], []
    while twin.time() < duration - 0.5 / SCANNER.rate:
        twin.step(max(1, math.ceil((scanner.next_time - twin.time()) / twin.period - 1e-6)))
        scan = scanner.scan(twin.data)
        ranges.append(scan.ranges)
        times.append(scan.time)
        truth.append(
            [0.5 * (c[0][0, :2] + c[1][0, :2]) - base for c in (cw.capsules(scan.time - twin.period) for cw in cws)]
        )
    return np.array(ranges), np.array(times), np.array(truth).reshape(len(times), len(cws), 2)


def scenes(quick: bool) -> dict:
    """The benchmark scenes: name -> (ranges, times, truth, background scans or None)."""
    laps = 1 if quick else 2
    empty = record((), (), 2.0, FURNITURE, seed=7)[0]
    walk, start, lap = loop(1.8, -35.0, 0.5, laps)
    walk2, start2, lap2 = loop(3.0, 0.0, 0.6, laps)
    a = at_range(1.5, 0.0)
    dur = laps * lap
    out = {
        "empty cell": (*record((), (), dur), None),
        "1 coworker walking among furniture, background learned": (*record((walk,), (start,), dur, FURNITURE), empty),
        "1 coworker standing at 2 m": (
            *record(((Stand(dur + 1.0),),), ((*at_range(2.0, 10.0), SCANNER.yaw + math.pi),), dur),
            None,
        ),
        "2 coworkers (one standing, one walking round behind)": (
            *record(((Stand(laps * lap2 + 1.0),), walk2), ((a[0], a[1], SCANNER.yaw + math.pi), start2), laps * lap2),
            None,
        ),
        "furniture without background (2 false pairs) + 1 walking": (*record((walk,), (start,), dur, FURNITURE), None),
    }
    return out


class _Replay:
    """A zero-argument callable: the next recorded scan through ``pipe`` (times keep increasing)."""

    def __init__(self, pipe: LaserPipeline, ranges: np.ndarray, period: float) -> None:
        self.pipe, self.ranges, self.period = pipe, [np.ascontiguousarray(r) for r in ranges], period
        self.i, self.t = 0, 0.0

    def __call__(self):
        r = self.ranges[self.i]
        self.i = (self.i + 1) % len(self.ranges)
        self.t += self.period
        return self.pipe.process(r, self.t)


def _stage_calls(pipe: LaserPipeline, ranges: np.ndarray, period: float):
    """The compiled stages alone: filters to candidates, and tracking on recorded candidate tables."""
    i = pipe._ints
    rs = [np.ascontiguousarray(r) for r in ranges]
    k = [0]

    def kernel():
        r = rs[k[0]]
        k[0] = (k[0] + 1) % len(rs)
        _pl._PROCESS.entry(
            r,
            pipe.angles,
            pipe._cos,
            pipe._sin,
            pipe._bg,
            pipe._params,
            pipe._state,
            pipe._age,
            pipe._r_t,
            pipe._r_s,
            pipe._r_fg,
            i[0],
            i[1],
            i[2],
            i[3],
            i[4],
            i[5],
            pipe._cand,
        )

    tables = []
    pipe.reset()
    replay = _Replay(pipe, ranges, period)
    for _ in ranges:
        replay()
        tables.append(pipe.candidate_table)
    tracker = pipe.tracker
    j, t = [0], [replay.t]

    def track():
        cand = tables[j[0]]
        j[0] = (j[0] + 1) % len(tables)
        t[0] += period
        _people.TRACK.entry(cand, t[0], tracker.params, tracker.table, tracker.state)

    return kernel, track


def _accuracy(pipe: LaserPipeline, ranges, times, truth) -> tuple[float, float, float]:
    """(torso RMS [m] over matched scans, share of scans where each coworker was found, people
    reported far from every coworker per scan)."""
    pipe.reset()
    errs, found, false = [], 0, 0
    for r, t, tr in zip(ranges, times, truth):
        det = pipe.process(r, t)
        for who in range(tr.shape[0]):
            d = [np.linalg.norm(p.torso_xy - tr[who]) for p in det.people]
            if d and min(d) < 0.3:
                errs.append(min(d))
                found += 1
        false += sum(1 for p in det.people if tr.shape[0] == 0 or np.linalg.norm(tr - p.torso_xy, axis=1).min() > 0.3)
    n = len(times) * max(1, truth.shape[1])
    return (
        float(np.sqrt(np.mean(np.square(errs)))) if errs else float("nan"),
        found / n if truth.shape[1] else float("nan"),
        false / len(times),
    )


def run(quick: bool, markdown: Path, out: Path) -> dict:
    """Record the scenes, warm up, time ``process`` per scan, print and record the section."""
    t0 = time.perf_counter()
    console = Console()
    res: dict = {
        "command": COMMAND + (" --quick" if quick else ""),
        "quick": bool(quick),
        "machine": machine_description(),
        "target_s": TARGET_S,
    }
    console.print(f"[bold]{res['command']}[/bold] on {res['machine']}")
    data = scenes(quick)
    pose = (SCANNER.position[0], SCANNER.position[1], SCANNER.yaw)  # the robot base is at the world origin (xy)
    angles = SCANNER.beam_angles()
    period = 1.0 / SCANNER.rate
    rows = []
    calls: dict[str, Callable[[], object]] = {}
    pipes = {}
    for name, (ranges, times, truth, empty) in data.items():
        pipe = LaserPipeline(angles, LaserConfig(), scanner_in_base=pose)
        if empty is not None:
            pipe.learn_background(empty)
        rms, rate, false = _accuracy(pipe, ranges, times, truth)  # also the warm-up pass
        pipe.reset()
        replay = _Replay(pipe, ranges, period)
        for _ in range(len(ranges)):
            replay()
        calls[name] = replay
        pipes[name] = (pipe, ranges)
        rows.append(
            {"scene": name, "scans": len(times), "torso_rms_m": rms, "found_rate": rate, "false_people_per_scan": false}
        )
    timing = compare(calls, rounds=5 if quick else 21)
    for r in rows:
        r["process_s"] = timing[r["scene"]]
        r["ratio_to_target"] = r["process_s"] / TARGET_S
    # stages and leg-centre methods on the typical scene
    typical = "1 coworker walking among furniture, background learned"
    pipe, ranges = pipes[typical]
    kernel, track = _stage_calls(pipe, ranges, period)
    empty = data[typical][3]
    methods = {}
    for m in ("silhouette", "circle_fit", "minimum"):
        p = LaserPipeline(angles, LaserConfig(leg_centre=m), scanner_in_base=pose)
        p.learn_background(empty)
        rp = _Replay(p, ranges, period)
        for _ in range(len(ranges)):
            rp()
        methods[f"process, leg_centre={m!r}"] = rp
    stage_t = compare(
        {
            "filters, background, segmentation, legs (one compiled call)": kernel,
            "tracking (one compiled call)": track,
            **methods,
        },
        rounds=5 if quick else 21,
    )
    stage_t["Python around them (process - the two calls)"] = max(
        0.0,
        timing[typical]
        - stage_t["filters, background, segmentation, legs (one compiled call)"]
        - stage_t["tracking (one compiled call)"],
    )
    res["scenes"] = rows
    res["stages_s"] = stage_t
    worst = max(r["process_s"] for r in rows)
    res["worst_s"] = worst
    res["target_met"] = bool(worst < TARGET_S)
    res["wall_s"] = time.perf_counter() - t0

    table = Table(title=f"LaserPipeline.process per 811-beam scan (target < {TARGET_S * 1e6:.0f} µs)")
    for col in ("scene", "scans", "median per scan", "/ target", "torso RMS", "found"):
        table.add_column(col)
    for r in rows:
        table.add_row(
            r["scene"],
            str(r["scans"]),
            fmt_time(r["process_s"]),
            f"{r['ratio_to_target']:.2f}",
            "-" if math.isnan(r["torso_rms_m"]) else f"{r['torso_rms_m'] * 100:.2f} cm",
            "-" if math.isnan(r["found_rate"]) else f"{r['found_rate']:.3f}",
        )
    console.print(table)
    st = Table(title=f"Stages, scene '{typical}'")
    st.add_column("part")
    st.add_column("time per scan")
    for k, v in stage_t.items():
        st.add_row(k, fmt_time(v))
    console.print(st)
    console.print(
        f"worst scene {fmt_time(worst)} per scan = {worst / TARGET_S:.2f} x the {TARGET_S * 1e6:.0f} µs"
        f" target: {'met' if res['target_met'] else 'MISSED'}"
    )
    write_section(markdown, "perception", markdown_body(res))
    return res


def markdown_body(res: dict) -> str:
    rows = [
        [
            r["scene"],
            str(r["scans"]),
            fmt_time(r["process_s"]),
            f"{r['ratio_to_target']:.2f}",
            "–" if math.isnan(r["torso_rms_m"]) else f"{r['torso_rms_m'] * 100:.2f} cm",
            "–" if math.isnan(r["found_rate"]) else f"{r['found_rate']:.3f}",
            f"{r['false_people_per_scan']:.2f}",
        ]
        for r in res["scenes"]
    ]
    return "\n".join(
        [
            "## Perception (laser people detector)",
            "",
            f"Command: `{res['command']}`. Machine: {res['machine']}.",
            "",
            "`LaserPipeline.process` (thesis sec. 3.2.1: clipping, eq. 3.11, eq. 3.12, background, legs, eq. 3.13,"
            " eq. 3.14, tracking, eq. 3.20) on 811-beam scans recorded on the twin (TiM-like scanner at the table"
            " corner, 20 mm noise, 15 Hz), replayed after a warm-up; median time per scan over interleaved rounds."
            " Torso RMS and found rate are against the coworkers' ground truth in the same scans (sanity check;"
            " the accuracy tests are in `tests/perception/laser`).",
            "",
            markdown_table(
                ["scene", "scans", "median per scan", "ratio to 200 µs", "torso RMS", "found", "false people / scan"],
                rows,
            ),
            "",
            "Stages on the scene with one coworker among furniture (background learned), and the leg-centre methods:",
            "",
            markdown_table(["part", "time per scan"], [[k, fmt_time(v)] for k, v in res["stages_s"].items()]),
            "",
            markdown_table(
                ["target", "measured", "verdict"],
                [
                    [
                        f"`process` on one 811-beam scan < {res['target_s'] * 1e6:.0f} µs",
                        f"worst scene {fmt_time(res['worst_s'])} ({res['worst_s'] / res['target_s']:.2f} x target)",
                        "met" if res["target_met"] else "**MISSED**",
                    ]
                ],
            ),
        ]
    )


__all__ = ["run", "record", "scenes", "markdown_body", "TARGET_S"]
