"""The closed loop of the thesis system, written once for the twin and for real devices.

Every cycle, on the loop clock ``t = robot.time()``:

1. the newest laser scan and IMU reading, if any arrived, go to the perception
   (:class:`~.perception.CellPerception`: laser pipeline, IMU calibration during the first
   ``calibration`` seconds, then fusion, sec. 3.2);
2. a source whose newest sample is older than its ``stale_after`` stands the robot still (the
   perceived pose is never used as if it were current), with a log line naming the source; so does
   an estimate that is not fresh; motion resumes when both are current again;
3. otherwise the task state machine (Alg. 3.4) gives the goal and the avoidance flag, and the
   controller (:class:`~.controller.JointVelocityController`) the joint velocity command; with a
   safety shield, the command passes through it with the reaction time T_r measured this cycle
   (:func:`reaction_time`: the perception's and the IMU reading's age, the cycle, the robot's
   reaction), and the record keeps the shield's evidence (every S_p term, :data:`~.record.EVIDENCE`);
4. the command goes to the :class:`~safecobot.robots.Robot`, which checks it against the joint
   position and velocity limits, and ``robot.step()`` advances one cycle (one simulated
   millisecond on the twin; one DirectServo round trip on a real iiwa).

A per-cycle :class:`~.record.CycleRecord` keeps what the loop saw and did; observers (the twin's
ground truth, the live viewer) are called every ``tick`` seconds of loop time. When the robot
stops answering or a command is refused, the loop halts the robot (zero velocity, then the
robot's own stop where it has one) and re-raises the typed error.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._settings import number
from ..control import TaskStateMachine
from ..errors import (
    ConfigurationError,
    DeviceError,
    DeviceTimeoutError,
    InputValueError,
    StaleSampleError,
    StaleScanError,
)
from ..geometry import PairwiseQuery
from ..kinematics import capsule_table
from ..robots import Robot
from ..safety.shield import MODES, SafetyShield, ShieldInfo
from .controller import JointVelocityController
from .perception import CellPerception
from .record import CALIBRATING, CONTROLLING, HELD_PERCEPTION, HELD_STALE_SOURCE, NO_SHIELD, CycleRecord
from .sources import ImuSource, ScanSource, age

log = logging.getLogger("safecobot.cell")

#: A cycle longer than this many nominal periods is a missed deadline.
DEADLINE_FACTOR = 1.5


def reaction_time(perception: float, imu: float, cycle: float, robot: float) -> float:
    """T_r of the protective separation distance [s] from what was measured this cycle.

    The perceived coworker is as old as the older of its inputs: ``perception`` (the newest scan's
    age plus the laser filter's delay) and ``imu`` (the newest IMU reading's age); the command then
    takes a ``cycle`` of the loop to be computed and sent, and the robot ``robot`` (its reaction: on
    KST the measured round trip) to act on it::

        T_r = max(perception, imu) + cycle + robot

    Every part [s] must be finite and >= 0 (InputValueError naming it otherwise).
    """
    for name, value in (("perception", perception), ("imu", imu), ("cycle", cycle), ("robot", robot)):
        if not (0.0 <= value < math.inf):
            raise InputValueError(f"reaction time part {name!r} must be finite and >= 0 s, got {value}")
    return max(perception, imu) + cycle + robot


def robot_reaction(robot) -> float:
    """The robot's reaction time [s]: its measured ``round_trip`` where it has one (a real iiwa's
    command-to-feedback time), else its ``period`` (a command acts in the next step)."""
    measured = getattr(robot, "round_trip", None)
    if isinstance(measured, (int, float)) and 0.0 < measured < math.inf:
        return float(measured)
    return float(robot.period)


@dataclass
class LoopStats:
    """What the loop measured about itself and its sources (loop clock, seconds)."""

    wall_time_s: float = 0.0
    cycles: int = 0
    stale_events: int = 0
    scan_ages: list | None = None
    imu_ages: list | None = None
    stopped_by: str = ""
    task_done_t: float = math.nan  # loop time of the first cycle with the task completed [s]


class CellLoop:
    """One cell's closed loop (see the module docstring).

    Parameters
    ----------
    robot : Robot
        The twin or a real robot.
    scans, imus : ScanSource, ImuSource
        The laser scanner and the coworker's IMUs.
    perception : CellPerception
        Turns their samples into the perceived coworker.
    controller : JointVelocityController
        The avoidance controller (or any other with that protocol).
    task : TaskStateMachine or None
        The path's state machine (Alg. 3.4); None holds ``hold_point``.
    hold_point : array_like (3,), optional
        The TCP's goal when there is no path [m], base frame.
    goal_pauses : bool
        Alg. 3.4's goal stops while the coworker is in the safety zone; False keeps it moving.
    tick : float
        Observer period [s] of loop time (100 Hz).
    observers : sequence of callables ``observer(loop)``
        Called after the robot's step every ``tick``, with this loop (read its attributes).
    shield : SafetyShield, optional
        The speed-and-separation shield (:mod:`safecobot.safety.shield`): every command of the
        controller passes through it, against the perceived coworker's reachable occupancy with the
        reaction time measured each cycle (:meth:`reaction_terms`); None runs the controller's command
        as it is.
    give_up_after : float
        A sensor stale for this long [s] without a break ends the run: the robot is halted (zero
        velocity, then its stop) and :class:`~safecobot.errors.StaleScanError` (scanner) or
        :class:`~safecobot.errors.StaleSampleError` (IMUs) is raised. Shorter outages only stand
        the robot still.
    """

    def __init__(
        self,
        robot: Robot,
        scans: ScanSource,
        imus: ImuSource,
        perception: CellPerception,
        controller: JointVelocityController,
        task: TaskStateMachine | None,
        *,
        hold_point=None,
        goal_pauses: bool = True,
        tick: float = 0.01,
        observers: tuple[Callable[[CellLoop], None], ...] = (),
        shield: SafetyShield | None = None,
        give_up_after: float = 5.0,
    ) -> None:
        if task is None and hold_point is None:
            raise ConfigurationError("a cell loop needs a task path or a hold point")
        self.robot, self.scans, self.imus = robot, scans, imus
        self.perception, self.controller, self.task = perception, controller, task
        self.hold_point = None if hold_point is None else np.asarray(hold_point, float).reshape(3)
        self.goal_pauses = bool(goal_pauses)
        self.period = float(robot.period)
        self.tick_cycles = max(1, round(number("tick [s]", tick, low=0.0, low_open=True) / self.period))
        # the task's completion time is noted every tick (the compiled loop calls observers too), and to
        # the cycle by the Python loop's own cycle
        self.observers = (_note_task_done, *observers)
        self.give_up_after = number("give_up_after [s]", give_up_after, low=0.0, low_open=True)
        self._stale_since = math.nan
        n = robot.model.n
        self.record = CycleRecord(n)
        self.qd_cmd = np.zeros(n)
        self.shield = shield
        self._qd_nominal = np.zeros(n)  # the controller's command before the shield
        self.shield_info: ShieldInfo | None = None
        self._pairs: dict[int, PairwiseQuery] = {}  # robot-coworker distances for the evidence's v_r
        self._t_prev = math.nan
        self.stats = LoopStats(scan_ages=[], imu_ages=[])
        # the state of the current cycle, for observers
        self.k = 0
        self.t = 0.0
        self.goal = np.zeros(3)
        self.active = True
        self.ready = False
        self.mode = CALIBRATING
        self.stale_source = ""
        self._scan_unused: float | None = None  # time of a scan not acted on yet
        self._imu_unused: float | None = None

    # ------------------------------------------------------------------ one cycle
    def _goal(self) -> tuple[np.ndarray, bool]:
        if self.task is not None:
            return self.task.goal, self.task.avoidance_active
        assert self.hold_point is not None
        return self.hold_point, True

    def _check_sources(self, t: float) -> str:
        """Name of a stale source ('' if none), logging each change."""
        stale = ""
        if t >= self.perception.calibration_end:
            if age(self.scans.latest(), t) > self.scans.stale_after:
                stale = "laser scanner"
            elif age(self.imus.latest(), t) > self.imus.stale_after:
                stale = "IMU stream"
        if stale != self.stale_source:
            if stale:
                src = self.scans if stale == "laser scanner" else self.imus
                a = age(src.latest(), t)
                shown = "no sample yet" if math.isinf(a) else f"newest sample {a * 1e3:.0f} ms old"
                log.warning("%s stale (%s, limit %.0f ms): the robot stands still", stale, shown, src.stale_after * 1e3)
                self.stats.stale_events += 1
            else:
                log.warning("%s fresh again: the robot resumes", self.stale_source)
            self.stale_source = stale
            self._stale_since = t if stale else math.nan
        if stale and t - self._stale_since >= self.give_up_after:
            src = self.scans if stale == "laser scanner" else self.imus
            a = age(src.latest(), t)
            shown = "no sample yet" if math.isinf(a) else f"newest sample {a:.1f} s old"
            error = StaleScanError if stale == "laser scanner" else StaleSampleError
            raise error(
                f"{stale} stale for {t - self._stale_since:.1f} s ({shown}; the loop gives up after "
                f"{self.give_up_after:g} s): the robot is stopped"
            )
        return stale

    def _sense(self, t: float) -> str:
        """The start of a cycle at loop time ``t``: poll the sources, feed the perception, check
        staleness, decide whether the controller may act (:attr:`ready`, :attr:`mode`); returns the
        stale source ('' if none)."""
        perception = self.perception
        scan = self.scans.poll(t)
        if scan is not None:
            perception.on_scan(scan)
            self._scan_unused = scan.time
        imu = self.imus.poll(t)
        if imu is not None:
            perception.on_imus(imu)
            self._imu_unused = imu.time
        stale = self._check_sources(t)
        self.ready = perception.ready and not stale
        if self.ready:
            self.mode = CONTROLLING
            if self._scan_unused is not None:  # the age of a sample when it is first acted on
                self.stats.scan_ages.append(t - self._scan_unused)  # type: ignore[union-attr]
                self._scan_unused = None
            if self._imu_unused is not None:
                self.stats.imu_ages.append(t - self._imu_unused)  # type: ignore[union-attr]
                self._imu_unused = None
        else:  # never act on an old or missing pose: stand still
            self.mode = (
                HELD_STALE_SOURCE if stale else (HELD_PERCEPTION if perception.pose is not None else CALIBRATING)
            )
        return stale

    def cycle(self) -> None:
        """Run one cycle (see the module docstring)."""
        robot = self.robot
        t = robot.time()
        self._sense(t)
        q, qd = robot.joint_positions(), robot.joint_velocities()
        goal, active = self._goal()
        d_min, in_zone, step_us = math.nan, False, math.nan
        alpha, shield_mode, shield_us = 1.0, NO_SHIELD, math.nan
        evidence, limiting = None, (-1, -1)
        if self.ready:
            human, hvel = self.perception.table()
            out = self.qd_cmd if self.shield is None else self._qd_nominal
            c0 = time.perf_counter()
            _, info = self.controller.step(q, qd, goal, human, hvel, active=active, out=out)
            step_us = 1e6 * (time.perf_counter() - c0)
            if self.shield is not None:
                alpha, shield_mode, shield_us, evidence, limiting = self._shielded(t, q, qd, human)
            d_min, in_zone = info.d_min, bool(info.in_safety_zone)
            if self.task is not None and alpha > 0.0:
                # the goal advances with the share of the command the shield let through: held back, the
                # robot does not fall behind a goal that runs on (and then rush to catch up)
                dt = self.period * alpha
                if self.goal_pauses:
                    self.task.step(dt, info)
                else:
                    self.task.step(dt, in_zone=False, tcp=info.eef)
                if self.task.completed and math.isnan(self.stats.task_done_t):
                    self.stats.task_done_t = t
        else:
            self.qd_cmd[:] = 0.0
            self.shield_info = None
        robot.command_joint_velocities(self.qd_cmd)
        robot.step()
        rec = self.record
        period = t - rec.column("t")[-1] if rec.size else math.nan
        rec.append(
            t,
            period,
            q,
            self.qd_cmd,
            goal,
            d_min,
            in_zone,
            active,
            self.mode,
            step_us,
            alpha,
            shield_mode,
            shield_us,
            evidence,
            limiting,
            self.shield_info is not None and self.shield_info.retreating and shield_mode >= 0,
        )
        self.t, self.goal, self.active = t, goal, active
        self._t_prev = t

    def reaction_terms(self, t: float) -> tuple[float, float, float, float]:
        """The measured parts of T_r at loop time ``t`` [s]: perception (scan age + laser filter delay),
        the newest IMU reading's age, the loop's cycle (the last measured period, at least the nominal
        one) and the robot's reaction (:func:`robot_reaction`); :func:`reaction_time` combines them."""
        imu = self.imus.latest()
        imu_age = 0.0 if imu is None else max(0.0, t - imu.time)
        last = t - self._t_prev
        cycle = max(self.period, last) if math.isfinite(last) else self.period
        return max(0.0, self.perception.latency), imu_age, cycle, robot_reaction(self.robot)

    def _closing_speed(self, q, human, i: int, j: int) -> float:
        """The robot's speed [m/s] towards coworker capsule ``j`` at its closest pair with robot capsule
        ``i`` under this cycle's command (the pair's distance rate, the coworker held still; >= 0)."""
        pair = self._pairs.get(human.shape[0])
        if pair is None:
            pair = self._pairs[human.shape[0]] = PairwiseQuery(self.robot.model.capsule_pack.shape[0], human.shape[0])
        pair.b[:] = human
        capsule_table(self.robot.model, q, out=pair.a)
        d0 = float(pair.run().distances[i, j])
        capsule_table(self.robot.model, q + self.period * self.qd_cmd, out=pair.a)
        d1 = float(pair.run().distances[i, j])
        return max(0.0, (d0 - d1) / self.period)

    def _shielded(self, t: float, q, qd, human) -> tuple[float, int, float, tuple, tuple[int, int]]:
        """Pass the controller's command (in ``_qd_nominal``) through the shield into ``qd_cmd``; returns
        the scale, the shield's mode index, its step time [µs], the cycle's evidence (the values of
        :data:`~.record.EVIDENCE`) and the limiting pair. Nobody perceived: the command as it is."""
        shield = self.shield
        assert shield is not None
        terms = self.reaction_terms(t)
        latency = reaction_time(*terms)  # the coworker's age when the robot acts on the command
        nan = math.nan
        if human.shape[0] == 0:
            self.qd_cmd[:] = self._qd_nominal
            self.shield_info = None
            return 1.0, MODES.index("free"), nan, (latency, *terms, *(nan,) * 8), (-1, -1)
        c0 = time.perf_counter()
        _, sinfo = shield.step(q, qd, self._qd_nominal, human, self.perception.tracked, latency, out=self.qd_cmd)
        us = 1e6 * (time.perf_counter() - c0)
        self.shield_info = sinfo
        i, j, _ = sinfo.limiting
        occ = shield.config.occupancy
        if i >= 0 and j >= 0:
            v_r = self._closing_speed(q, human, i, j)
            c = occ.intrusion if j < self.perception.tracked else occ.other_intrusion
            sep = (sinfo.human_speed, v_r, sinfo.stop_time, v_r * sinfo.stop_time, c)
        else:
            sep = (nan,) * 5
        evidence = (latency, *terms, *sep, occ.position_uncertainty, shield.config.clearance, sinfo.d_min)
        return float(sinfo.alpha), MODES.index(sinfo.mode), us, evidence, (i, j)

    # ------------------------------------------------------------------ the run
    def run(self, duration: float, progress: Callable[[float], None] | None = None) -> CycleRecord:
        """Run for ``duration`` seconds of loop time (or until the task is completed and has been held
        for the rest of that time); returns the record.

        Raises
        ------
        DeviceError, DeviceTimeoutError, ...
            The robot or a source failed: the robot was halted first (:meth:`halt`).
        """
        duration = number("duration [s]", duration, low=0.0, low_open=True)
        t_end = self.robot.time() + duration
        self.perception.begin(self.robot.time())
        wall0 = time.perf_counter()
        try:
            self._cycles(t_end - 0.5 * self.period, progress)
        except BaseException as exc:
            self.stats.stopped_by = f"{type(exc).__name__}: {exc}"
            self.halt(f"the loop stopped on {type(exc).__name__}")
            raise
        finally:
            self.stats.wall_time_s = time.perf_counter() - wall0
            self.stats.cycles = self.k
        if callable(getattr(self.robot, "stop", None)):  # a real robot: bring it to rest and leave servo mode
            self.halt("the run ended", level=logging.INFO)
        return self.record

    def _cycles(self, last: float, progress: Callable[[float], None] | None) -> None:
        """Cycles until the loop time reaches ``last`` [s], observers every tick, progress every 1000."""
        while True:
            self.cycle()
            self.k += 1
            if self.k % self.tick_cycles == 0:
                for observer in self.observers:
                    observer(self)
            if progress is not None and self.k % 1000 == 0:
                progress(self.t)
            if self.robot.time() >= last:
                break

    def halt(self, why: str, level: int = logging.WARNING) -> None:
        """Stop the robot: zero velocity for one cycle, then the robot's own ``stop()`` if it has one
        (the KST client leaves servo mode). Failures of a robot that no longer answers are logged."""
        log.log(level, "%s: halting the robot (zero velocity, then stop)", why)
        try:
            self.robot.command_joint_velocities(np.zeros(self.robot.model.n))
            self.robot.step()
        except (DeviceError, DeviceTimeoutError, OSError) as exc:
            log.warning("the robot did not take the zero-velocity command: %s", exc)
        except Exception as exc:  # noqa: BLE001 - halting must go on to the stop whatever the robot raised
            log.warning("zero-velocity command failed: %s", exc)
        stop = getattr(self.robot, "stop", None)
        if callable(stop):
            try:
                stop()
            except Exception as exc:  # noqa: BLE001 - as above
                log.warning("the robot's stop failed: %s", exc)


def _note_task_done(loop: CellLoop) -> None:
    """Observer: the loop time of the first tick that finds the task completed (:attr:`LoopStats.task_done_t`)."""
    if loop.task is not None and loop.task.completed and math.isnan(loop.stats.task_done_t):
        loop.stats.task_done_t = loop.t


def loop_metrics(loop: CellLoop) -> dict:
    """The loop's own timing figures (keys of metrics.json): cycle period, deadline misses, source
    latencies (age of a sample when the controller first acts on it), cycles held and why."""
    rec = loop.record
    period = rec.column("period")[1:]
    mode = rec.column("mode")
    us = rec.column("control_us")
    us = us[np.isfinite(us)]
    scan_ages = np.asarray(loop.stats.scan_ages, float)
    imu_ages = np.asarray(loop.stats.imu_ages, float)
    late = period > DEADLINE_FACTOR * loop.period
    return {
        "cycles": int(rec.size),
        "cycle_period_ms_p50": float(np.median(period) * 1e3) if period.size else math.nan,
        "cycle_period_ms_p99": float(np.percentile(period, 99) * 1e3) if period.size else math.nan,
        "deadline_miss_fraction": float(np.mean(late)) if period.size else 0.0,
        "scan_latency_ms_p50": float(np.median(scan_ages) * 1e3) if scan_ages.size else math.nan,
        "imu_latency_ms_p50": float(np.median(imu_ages) * 1e3) if imu_ages.size else math.nan,
        "control_step_us_p50": float(np.median(us)) if us.size else math.nan,
        "control_step_us_p99": float(np.percentile(us, 99)) if us.size else math.nan,
        "cycles_held_for_stale_perception": int(np.sum(mode == HELD_PERCEPTION)),
        "cycles_held_for_stale_sensor": int(np.sum(mode == HELD_STALE_SOURCE)),
        "stale_sensor_events": int(loop.stats.stale_events),
        "task_time_s": task_time(loop),
    }


def shield_metrics(loop: CellLoop, mode: str) -> dict:
    """What the shield did (keys of metrics.json): its mode, the mean scale of the commands it passed,
    the cycles it scaled or braked, how often it began to brake, its step time."""
    if loop.shield is None:
        return {"shield": "off"}
    rec = loop.record
    sm = rec.column("shield_mode")
    on = sm != NO_SHIELD
    alpha = rec.column("alpha")[on]
    us = rec.column("shield_us")
    us = us[np.isfinite(us)]
    braking = (sm == MODES.index("braking")) | (sm == MODES.index("stopped"))
    starts = int(np.sum(braking[1:] & ~braking[:-1]) + (braking[0] if braking.size else 0))
    t_r = rec.column("t_r")
    t_r = t_r[np.isfinite(t_r)]
    return {
        "shield": mode,
        "alpha_mean": float(np.mean(alpha)) if alpha.size else 1.0,
        "cycles_shield_scaled": int(np.sum(sm == MODES.index("scaled"))),
        "cycles_shield_braking": int(np.sum(braking)),
        "stops": starts,
        "reaction_time_ms_p50": float(np.median(t_r) * 1e3) if t_r.size else math.nan,
        "reaction_time_ms_max": float(np.max(t_r) * 1e3) if t_r.size else math.nan,
        "shield_step_us_p50": float(np.median(us)) if us.size else math.nan,
        "shield_step_us_p99": float(np.percentile(us, 99)) if us.size else math.nan,
    }


def task_time(loop: CellLoop) -> float:
    """Loop time [s] from the run's first cycle to the first cycle with the task completed (NaN if it
    never was; a hold point's is :func:`~.metrics.hold_time`, from the TCP)."""
    rec = loop.record
    if not rec.size:
        return math.nan
    return float(loop.stats.task_done_t - rec.column("t")[0])


__all__ = [
    "DEADLINE_FACTOR",
    "CellLoop",
    "LoopStats",
    "loop_metrics",
    "reaction_time",
    "robot_reaction",
    "shield_metrics",
    "task_time",
]
