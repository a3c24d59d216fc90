"""``safecobot bench shield``: the cost of one safety-shield step, next to the avoidance step.

Target: ``SafetyShield.step`` (speed-and-separation check of one joint-velocity command: one
cycle of it, then the fail-safe braking sampled at 20 instants with its torques, the swept robot
capsules against the coworker's reachable occupancy at the same instants, the retreat test and
the scale search) under 50 µs p50 from Python for the iiwa 14 (7 DoF, 4 capsules) against 7
human capsules (a tracked coworker's torso and four arm capsules, two untracked people), in every
case the shield meets:

- free: the coworker far, the command passes as it is (one check);
- scaled: the coworker near, the command is scaled (the nominal check fails, the retreat test,
  the scale search from the previous cycle's scale); once with the coworker standing (the scale
  repeats) and once walking in at 1.6 m/s (the scale falls cycle by cycle, from a fresh shield);
- stopped: standing still is all that passes;
- braking: even standing still fails, the robot follows its braking trajectory to rest (each
  episode from a fresh shield).

Every call is timed on its own (p50 / p99 over all calls), the cases in interleaved rounds after
a warm-up; beside each state the avoidance controller's step (``AvoidanceController.step``, the
command the shield wraps in the cell) on the same robot state and human capsules.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from ... import kinematics, robots
from ...control import AvoidanceConfig, AvoidanceController
from ...safety import SafetyShield
from ._report import machine_description, markdown_table, write_section
from ._timing import fmt_time

COMMAND = "safecobot bench shield"
TARGET_P50_S = 50e-6
DT = 0.01
LATENCY = 0.1
TRACKED = 5
#: The nominal command: joint 2 leans the arm towards +x, where the coworker stands [rad/s].
NOMINAL = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
#: Where the coworker stands (x [m]) in each state, and the robot's joint speeds there.
FREE_X, SCALED_X, STOPPED_X, BRAKING_X = 3.0, 2.0, 1.5, 1.0
#: The coworker walking in: x per cycle at 1.6 m/s from 2.2 m to 1.74 m (the scale falls from 1 to 0).
APPROACH_X = tuple(2.2 - 1.6 * DT * i for i in range(30))


def human(x: float) -> np.ndarray:
    """Seven capsules (7, 7) [m]: a tracked coworker at (x, 0.1) (torso, four arm capsules), an
    untracked person at (x, -0.6) and one behind the robot at (-x, 0.4)."""
    arms = [[x, 0.1, 1.4, x + 0.1, 0.3, 1.2, 0.05]] * 4
    return np.array(
        [
            [x, 0.1, 0.9, x, 0.1, 1.5, 0.18],
            *arms,
            [x, -0.6, 0.0, x, -0.6, 1.7, 0.2],
            [-x, 0.4, 0.0, -x, 0.4, 1.7, 0.2],
        ]
    )


def _timed(fn: Callable[[], object], out: list[float]) -> None:
    clock = time.perf_counter_ns
    t0 = clock()
    fn()
    out.append((clock() - t0) * 1e-9)


class _Cases:
    """The shield's and the controller's calls of every case, and their per-call times."""

    def __init__(self, calls: int) -> None:
        self.model = robots.iiwa14()
        self.q = robots.HOME.copy()
        self.zero = np.zeros(self.model.n)
        self.calls = calls
        self.goal = kinematics.tcp_pose(self.model, self.q)[:3, 3] + [0.1, 0.0, 0.0]
        self.controller = AvoidanceController(self.model, AvoidanceConfig())
        self.out = np.empty(self.model.n)
        self.ctrl_out = np.empty(self.model.n)
        self.standing = {x: SafetyShield(self.model, dt=DT) for x in (FREE_X, SCALED_X, STOPPED_X)}
        self.times: dict[str, list[float]] = {}
        self.modes: dict[str, set[str]] = {}

    def standing_case(self, case: str, x: float) -> None:
        shield, h = self.standing[x], human(x)
        v = np.zeros((h.shape[0], 2, 3))

        def step() -> None:
            shield.step(self.q, self.zero, NOMINAL, h, TRACKED, LATENCY, out=self.out)

        def control() -> None:
            self.controller.step(self.q, self.zero, self.goal, h, v, out=self.ctrl_out)

        for _ in range(self.calls):
            _timed(step, self.times.setdefault(case, []))
            _timed(control, self.times.setdefault(f"{case}: avoidance step", []))
        self.modes.setdefault(case, set()).add(shield.step(self.q, self.zero, NOMINAL, h, TRACKED, LATENCY)[1].mode)

    def approach(self) -> None:
        shield = SafetyShield(self.model, dt=DT)
        for x in APPROACH_X:
            h = human(x)
            res = [None]

            def step(h=h, res=res) -> None:
                res[0] = shield.step(self.q, self.zero, NOMINAL, h, TRACKED, LATENCY, out=self.out)[1]

            _timed(step, self.times.setdefault("scaled, coworker walking in", []))
            self.modes.setdefault("scaled, coworker walking in", set()).add(res[0].mode)  # type: ignore[attr-defined]

    def braking(self) -> None:
        """Episodes from a fresh shield: the robot moving at NOMINAL, the coworker too close to stand."""
        h = human(BRAKING_X)
        for _ in range(max(1, self.calls // 40)):
            shield = SafetyShield(self.model, dt=DT)
            q, qd = self.q.copy(), NOMINAL.copy()
            for _ in range(200):
                res = [None]

                def step(q=q, qd=qd, res=res, shield=shield) -> None:
                    res[0] = shield.step(q, qd, NOMINAL, h, TRACKED, LATENCY, out=self.out)[1]

                t: list[float] = []
                _timed(step, t)
                mode = res[0].mode  # type: ignore[attr-defined]
                if mode != "braking":
                    break
                self.times.setdefault("braking", []).extend(t)
                self.modes.setdefault("braking", set()).add(mode)
                q, qd = q + DT * self.out, self.out.copy()

    def round(self) -> None:
        self.standing_case("free", FREE_X)
        self.standing_case("scaled", SCALED_X)
        self.approach()
        self.standing_case("stopped", STOPPED_X)
        self.braking()


SHIELD_CASES = ("free", "scaled", "scaled, coworker walking in", "stopped", "braking")


def measure(quick: bool) -> dict:
    """Per-call p50 / p99 [s] of every case (and the avoidance step on the standing states)."""
    calls, rounds = (40, 3) if quick else (200, 15)
    warm = _Cases(calls)
    warm.round()  # Numba's cache loaded, first calls done
    cases = _Cases(calls)
    for _ in range(rounds):
        cases.round()
    res: dict[str, dict] = {}
    for name, t in cases.times.items():
        arr = np.asarray(t)
        p50, p99 = np.percentile(arr, [50, 99])
        res[name] = {"p50_s": float(p50), "p99_s": float(p99), "calls": int(arr.size)}
        modes = cases.modes.get(name, set()) - {""}
        if modes:
            res[name]["modes"] = sorted(modes)
    return res


def run(quick: bool, markdown: Path, out: Path) -> dict:
    console = Console()
    res = measure(quick)
    worst = max(res[c]["p50_s"] for c in SHIELD_CASES)
    met = worst < TARGET_P50_S
    rows = []
    for case in SHIELD_CASES:
        r = res[case]
        ctrl = res.get(f"{case}: avoidance step")
        rows.append(
            [
                case,
                ", ".join(r.get("modes", [])),
                fmt_time(r["p50_s"]),
                fmt_time(r["p99_s"]),
                str(r["calls"]),
                fmt_time(ctrl["p50_s"]) if ctrl else "-",
                fmt_time(ctrl["p99_s"]) if ctrl else "-",
            ]
        )
    header = ["case", "shield mode", "shield p50", "shield p99", "calls", "avoidance p50", "avoidance p99"]
    table = Table(title="SafetyShield.step, iiwa 14 (7 DoF, 4 capsules), 7 human capsules, 20 samples")
    for col in header:
        table.add_column(col)
    for row in rows:
        table.add_row(*row)
    console.print(table)
    verdict = "met" if met else "MISSED"
    console.print(f"worst shield p50 {fmt_time(worst)}; target < {fmt_time(TARGET_P50_S)} in every case: {verdict}")
    body = "\n".join(
        [
            "## Safety shield step (speed and separation, with the fail-safe braking)",
            "",
            f"Command: `{COMMAND}{' --quick' if quick else ''}`. Machine: {machine_description()}.",
            "",
            "`SafetyShield.step` from Python for the iiwa 14 (7 DoF, 4 capsules) against 7 human capsules (a tracked"
            " coworker's torso and four arm capsules, two untracked people), 20 braking samples, 10 ms cycle, 0.1 s"
            " perception latency, the nominal command leaning the arm towards the coworker. Cases: *free* (coworker"
            f" at {FREE_X:g} m, one check), *scaled* (at {SCALED_X:g} m: the nominal check fails, then the retreat"
            " test and the scale search from the previous cycle's scale), *scaled, coworker walking in* (from"
            f" {APPROACH_X[0]:g} m at 1.6 m/s, the scale falling each cycle, from a fresh shield), *stopped* (at"
            f" {STOPPED_X:g} m standing still is all that passes) and *braking* (moving, at {BRAKING_X:g} m: even"
            " standing still fails, the braking trajectory is followed to rest). Every call timed on its own, the"
            " cases in interleaved rounds after a warm-up; beside them `AvoidanceController.step` (the command the"
            " shield wraps in the cell) on the same robot state and human capsules.",
            "",
            markdown_table(header, rows),
            "",
            markdown_table(
                ["target", "measured", "verdict"],
                [
                    [
                        f"shield step p50 < {fmt_time(TARGET_P50_S)} in every case",
                        f"worst p50 {fmt_time(worst)}",
                        "met" if met else "**MISSED**",
                    ]
                ],
            ),
        ]
    )
    write_section(markdown, "shield", body)
    return {"cases": res, "worst_p50_s": worst, "target_p50_s": TARGET_P50_S, "target_met": met}
