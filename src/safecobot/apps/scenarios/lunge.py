"""``safecobot run lunge``: the coworker works beside the cell, then lunges at the robot at the assumed maximum speeds.

The robot drives its TCP along a line over the table in the base y direction and back at 0.26 m/s
(the line of thesis test 1). The coworker works at a bench spot 1.9 m from the robot base, beside one
side of the robot table and outside the robot's reach. At a moment drawn from the run's seed the
coworker lets the working arm drop, walks straight to the table edge at the ISO 13855 walking speed
(1.6 m/s) and thrusts the hand towards the point where the nominal path puts the TCP at the hand's
arrival, with the wrist at most at the ISO 13855 arm speed (2.0 m/s, the peak of the minimum-jerk
reach). After holding the hand there for a second the coworker withdraws to the bench.

Seeding: the packaged cell file ``lunge.toml`` is the lunge of seed 0. For any other seed,
:func:`task` replaces the coworker's start and script with :func:`lunge_script` of that seed: the
side of the table (base +x or +y, the faces the laser scanner watches, :data:`SIDES`) and the lunge
moment (uniform in :data:`MOMENT_RANGE` after t = 0) come from
``numpy.random.default_rng((seed, STREAM))``, so the same seed always gives the same run and the
cell's own sensor noise (seeded by the same seed) stays independent of the draw.
The motion is made of the coworker's ordinary script steps (stand, reach, lower_arm, walk), nothing
is moved outside them.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from rich.console import Console

from ...cell import CellSpec
from ...cell.files import packaged
from ...cell.twin import coworker_dimensions
from ...errors import ConfigurationError, InputValueError, UnreachablePoseError
from ...sim import Coworker, LowerArm, Reach, Stand, Walk
from ._avoidance_cell import run_cell

#: What ``safecobot run lunge`` runs, in one line (``safecobot run --help``).
SUMMARY = "the coworker works beside the cell, then lunges at the robot at 1.6 m/s walking, 2.0 m/s arm (seeded)"

#: ISO 13855 speeds assumed for a person [m/s]: walking (whole body) and reaching (hand and arm).
WALK_SPEED = 1.6
ARM_SPEED = 2.0
#: The lunge starts (the working arm begins to drop) uniformly within this window [s].
MOMENT_RANGE = (2.5, 7.0)
#: Sides of the robot table the coworker may work at: name -> unit normal (world xy, pointing out). The
#: two faces next to the corner where the cell's laser scanner stands (``ScannerConfig.at_table_corner``,
#: corner (+x, +y)): from the other two the table hides the coworker's legs from the scanner near the
#: table, and no controller can keep away from a person it cannot see.
SIDES = {"+x": (1.0, 0.0), "+y": (0.0, 1.0)}
#: Bench spot: distance from the robot base along the side's normal [m] (outside the robot's reach).
BENCH_DISTANCE = 1.9
#: The walk ends with the torso axis this far outside the table edge [m] (torso radius + a few cm).
EDGE_CLEARANCE = 0.22
#: A second stream of the seed for the lunge's draw (the cell's noise draws from the seed itself).
STREAM = 0x1C6E

_CALIBRATION_STAND = 1.2  # s: the cell's IMU calibration (1 s) + 0.2 s, as in the other scenarios
_LOWER = 0.3  # s: the working arm drops at the lunge's onset
_HOLD = 1.0  # s the hand stays at the robot
_BACK_SPEED = 1.0  # m/s back to the bench


def draw(seed: int) -> tuple[str, float]:
    """The side (a key of :data:`SIDES`) and the lunge moment [s] of ``seed`` (an int >= 0)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputValueError(f"seed must be an int >= 0, got {seed!r}")
    rng = np.random.default_rng((int(seed), STREAM))
    side = tuple(SIDES)[int(rng.integers(len(SIDES)))]
    return side, float(rng.uniform(*MOMENT_RANGE))


def nominal_tcp(spec: CellSpec, t: float) -> np.ndarray:
    """Where the nominal task path puts the goal at time t [s] (world frame [m]), the goal setting off
    at the end of the calibration and never pausing (the coworker's plan cannot know the pauses)."""
    path = spec.task.path
    if path is None:
        raise ConfigurationError(f"cell {spec.name!r} has no task path for the lunge to aim at")
    left = max(0.0, t - spec.task.calibration)
    p = path.end
    for i, seg in enumerate(path.segments):
        dt = seg.length / path.speed_of(i)
        if left <= dt:
            p = seg.point_at(left * path.speed_of(i))
            break
        left -= dt
    return np.asarray(p, float) + spec.twin.layout.robot_base()


def lunge_script(spec: CellSpec, seed: int, speed: float = WALK_SPEED) -> tuple[tuple[float, float, float], tuple]:
    """The coworker's start ``(x, y, heading)`` and script for the lunge of ``seed`` in cell ``spec``.

    ``speed`` [m/s] is the walking speed of the lunge; the hand's peak speed is ``speed * 2.0 / 1.6``
    (the ISO 13855 ratio; 2.0 m/s at the default). Raises :class:`~safecobot.errors.InputValueError`
    for a bad seed or speed.
    """
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise InputValueError(f"human_speed must be a finite speed > 0 m/s, got {speed!r}")
    side, moment = draw(seed)
    n = np.array(SIDES[side])
    tangent = np.array([-n[1], n[0]])
    bench = BENCH_DISTANCE * n
    heading = math.atan2(tangent[1], tangent[0])  # working along the bench, the robot table on the left
    dims = coworker_dimensions(spec)
    work_target = (*(float(v) for v in bench + 0.3 * tangent + 0.2 * n), 1.05)  # on the bench ahead, right hand
    work = Reach("right", work_target, moment - _CALIBRATION_STAND)
    half = spec.twin.layout.table_half[0] if n[0] else spec.twin.layout.table_half[1]
    hand_speed = speed * ARM_SPEED / WALK_SPEED
    # the walk's end: at the table edge, in line with the TCP's nominal place at about the arrival
    guess = nominal_tcp(spec, moment + _LOWER + BENCH_DISTANCE / speed)
    along = float(np.dot(guess[:2], tangent))
    stop = (half + EDGE_CLEARANCE) * n + along * tangent
    walk = Walk((tuple(float(v) for v in stop),), speed=speed)
    arrive = moment + _LOWER + float(np.linalg.norm(stop - bench)) / speed
    before = (Stand(_CALIBRATION_STAND), work, LowerArm("right", _LOWER, move_time=_LOWER), walk)
    start = (float(bench[0]), float(bench[1]), heading)
    reach = _thrust(dims, start, before, spec, arrive, hand_speed)
    back = Walk((tuple(float(v) for v in bench),), speed=_BACK_SPEED)
    script = (*before, reach, LowerArm(reach.side, 0.5), back, Stand(60.0))
    return start, script


def _thrust(dims, start, before, spec, arrive, hand_speed):
    """The reach at the TCP's nominal place when the hand gets there, timed so that the wrist's peak
    speed is ``hand_speed``; the arm nearer the target, as far as it goes."""
    move = 0.3
    for _ in range(4):  # the target depends on the arrival time, the time on the target's distance
        target = nominal_tcp(spec, arrive + 0.5 * move)
        reach = None
        for side in ("right", "left"):
            for scale in (1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7):
                cand = _towards(dims, start, before, side, target, scale)
                if cand is not None:
                    reach = Reach(side, cand, move + _HOLD, move_time=1.0)
                    break
            if reach is not None:
                break
        if reach is None:
            raise UnreachablePoseError(f"the lunge cannot reach towards {target.tolist()}")
        move = _peak_wrist_speed(dims, start, (*before, reach), reach.side) / hand_speed
        reach = replace(reach, duration=move + _HOLD, move_time=move)
    return reach


def _towards(dims, start, before, side, target, scale):
    """The target, or the point ``scale`` of the arm's length from the shoulder towards it, if the
    coworker's ``side`` wrist can reach it after ``before``; None otherwise."""
    cw = Coworker(dims, (*before, Stand(0.1)), start=start, sway=0.0)
    s, _, _ = cw.capsules(cw.duration)
    shoulder = s[1 if side == "left" else 3]
    d = target - shoulder
    dist = float(np.linalg.norm(d))
    limit = scale * (dims.d3 + dims.d4)
    point = target if dist <= limit else shoulder + d * (limit / dist)
    try:
        Coworker(dims, (*before, Reach(side, tuple(point), 1.0)), start=start, sway=0.0)
    except UnreachablePoseError:
        return None
    return tuple(float(v) for v in point)


def _peak_wrist_speed(dims, start, script, side) -> float:
    """Largest wrist speed [m/s] of the last step of ``script`` (a reach) if it took 1 s, sampled at 1 ms."""
    cw = Coworker(dims, script, start=start, sway=0.0)
    t0 = cw.duration - script[-1].duration
    k = 2 if side == "left" else 4
    ts = t0 + np.linspace(0.0, script[-1].move_time, 1001)
    wrist = np.array([cw.capsules(t)[1][k] for t in ts])
    return float(np.max(np.linalg.norm(np.diff(wrist, axis=0), axis=1)) / (ts[1] - ts[0]))


def task(duration: float | None = None, human_speed: float | None = None, seed: int = 0) -> CellSpec:
    """The packaged cell with the lunge of ``seed`` (the packaged file is seed 0's) and the run's
    options: ``duration`` [s]; ``human_speed`` [m/s] the lunge's walking speed (default 1.6)."""
    spec = packaged("lunge")
    if seed != 0 or human_speed is not None:
        start, script = lunge_script(spec, seed, WALK_SPEED if human_speed is None else float(human_speed))
        cw = replace(spec.twin.coworker, start=start, script=script)
        summary = f"{spec.summary.rsplit(' Seed ', 1)[0]} {_which(seed, human_speed)}"
        spec = replace(spec, summary=summary, twin=replace(spec.twin, coworker=cw))
    return spec if duration is None else replace(spec, duration=float(duration))


def _which(seed: int, human_speed: float | None) -> str:
    side, moment = draw(seed)
    v = WALK_SPEED if human_speed is None else float(human_speed)
    return f"Seed {seed}: from the {side} side at t = {moment:.2f} s, walking at {v:g} m/s."


def run(
    out: Path,
    seed: int = 0,
    duration: float | None = None,
    console: Console | None = None,
    human_speed: float | None = None,
) -> dict:
    return run_cell(task(duration, human_speed, seed), out, seed, console)
