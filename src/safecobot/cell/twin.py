"""The twin cell of a :class:`~.spec.CellSpec`: the simulated iiwa, coworker, scanner and IMUs.

:func:`build_twin_world` builds the MuJoCo world (the robot at the task's start, the scripted
coworker, the laser scanner at its mounting, the fixtures); :class:`TwinScanSource` and
:class:`TwinImuSource` give its simulated scanner and IMUs the loop's source protocols (sampled
on the twin's clock, at their rates); :class:`TwinTruth` records the ground truth the metrics are
computed from (the controller never sees it): the true robot-coworker distance and its closest
points, robot-fixture distances, TCP speed, and the twin's state at a few instants for snapshots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import geometry, kinematics, robots
from ..perception import BodyDimensions, body_dimensions
from ..robots import RobotModel
from ..safety.braking import swept_reach
from ..sim import (
    Coworker,
    ImuSet,
    LaserScan,
    LaserScanner,
    ScannerConfig,
    TwinRobot,
    capsule_fixtures_part,
    scanner_mjcf_part,
)
from .perception import BACKGROUND_SCANS
from .sources import ImuSample, ScanSample
from .spec import CellSpec, robot_model

#: Beams of the simulated scanner per TiM model over 270° (TiM561/571: 1/3°, TiM551: 1°).
TIM_BEAMS = {"TiM571": 811, "TiM561": 811, "TiM551": 271}


def start_configuration(model: RobotModel, point) -> np.ndarray:
    """Joint positions with the TCP at ``point`` (base frame [m]) and the home pose's orientation."""
    T = kinematics.tcp_pose(model, robots.HOME)
    T[:3, 3] = point
    return kinematics.inverse(model, T, robots.HOME).q


def task_start(spec: CellSpec) -> np.ndarray:
    """Where the TCP starts: the task's ``start``, else the path's start, else the hold point [m]."""
    t = spec.task
    if t.start is not None:
        return np.asarray(t.start, float)
    if t.path is not None:
        return np.asarray(t.path.start, float)
    return np.asarray(t.hold_point, float)


def fixtures(spec: CellSpec) -> np.ndarray:
    """Fixed capsules (k, 7) of the cell in the base frame [m] (k = 0 without)."""
    f = spec.twin.fixtures
    return np.zeros((0, 7)) if f is None else np.ascontiguousarray(np.asarray(f, float).reshape(-1, 7))


def scanner_config(spec: CellSpec) -> ScannerConfig:
    """The simulated scanner: at the spec's mounting (base frame) or the table corner by default."""
    layout = spec.twin.layout
    beams = TIM_BEAMS.get(spec.scanner.model, 811)
    if spec.scanner.mounting is None:
        return ScannerConfig.at_table_corner(layout, n_beams=beams)
    x, y, z, yaw = spec.scanner.mounting
    base = layout.robot_base()
    return ScannerConfig(position=(base[0] + x, base[1] + y, base[2] + z), yaw=yaw, n_beams=beams)


def scanner_in_base(spec: CellSpec, config: ScannerConfig) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of the scanner in the robot base frame [m, m, rad]."""
    if spec.scanner.mounting is not None:
        x, y, _, yaw = spec.scanner.mounting
        return (float(x), float(y), float(yaw))
    base = spec.twin.layout.robot_base()
    return (config.position[0] - base[0], config.position[1] - base[1], config.yaw)


def coworker_dimensions(spec: CellSpec) -> BodyDimensions:
    return body_dimensions(spec.twin.coworker.percentile, spec.twin.coworker.sex)


@dataclass
class TwinWorld:
    """The built twin: the robot, its coworker, scanner and IMUs (one MuJoCo world)."""

    spec: CellSpec
    model: RobotModel
    twin: TwinRobot
    coworker: Coworker
    scanner: LaserScanner
    imus: ImuSet
    scan_config: ScannerConfig


def build_twin_world(spec: CellSpec, seed: int = 0) -> TwinWorld:
    """The twin world of ``spec`` (robot at the task's start, coworker at its start, sensors seeded)."""
    model = robot_model(spec.robot)
    layout = spec.twin.layout
    base = layout.robot_base()
    cfg = scanner_config(spec)
    cw_spec = spec.twin.coworker
    q0 = start_configuration(model, task_start(spec))
    cw = Coworker(coworker_dimensions(spec), cw_spec.script, seed=seed, start=cw_spec.start)
    static = fixtures(spec)
    parts = (scanner_mjcf_part(cfg),) + ((capsule_fixtures_part(static, base),) if len(static) else ())
    twin = TwinRobot(model, layout, parts=parts, coworker=cw, q0=q0)
    return TwinWorld(spec, model, twin, cw, LaserScanner(twin.mj, cfg, seed=seed), ImuSet(twin.mj, seed=seed), cfg)


def empty_cell_scans(spec: CellSpec, config: ScannerConfig, seed: int, count: int = BACKGROUND_SCANS) -> np.ndarray:
    """Scans (count, m) [m] of the cell without the coworker (the laser pipeline's background)."""
    model = robot_model(spec.robot)
    empty = TwinRobot(model, spec.twin.layout, parts=(scanner_mjcf_part(config),), q0=robots.HOME)
    sc = LaserScanner(empty.mj, config, seed=seed + EMPTY_CELL_SEED)
    return np.array([sc.scan(empty.data).ranges for _ in range(count)])


class TwinScanSource:
    """The twin's laser scanner as a :class:`~.sources.ScanSource`: a scan whenever one is due."""

    def __init__(self, scanner: LaserScanner, twin: TwinRobot, stale_after: float) -> None:
        self.scanner, self.twin = scanner, twin
        self.angles = scanner.angles
        self.rate_hz = float(scanner.config.rate)
        self.stale_after = float(stale_after)
        self._latest: ScanSample | None = None
        self.last_scan: LaserScan | None = None  # the full scan (with ground truth) of the newest sample

    def poll(self, now: float) -> ScanSample | None:
        if not self.scanner.is_due(now):
            return None
        s = self.scanner.scan(self.twin.data)
        self.last_scan = s
        self._latest = ScanSample(s.ranges, s.time, float(now), s.time, s.index)
        return self._latest

    def latest(self) -> ScanSample | None:
        return self._latest

    def close(self) -> None:
        pass  # nothing to release: the scanner lives in the twin


class TwinImuSource:
    """The twin's IMUs as an :class:`~.sources.ImuSource`: a reading whenever one is due (100 Hz)."""

    def __init__(self, imus: ImuSet, twin: TwinRobot, stale_after: float) -> None:
        self.imus, self.twin = imus, twin
        self.names = tuple(imus.names)
        self.rate_hz = float(imus.config.rate)
        self.stale_after = float(stale_after)
        self._latest: ImuSample | None = None

    def poll(self, now: float) -> ImuSample | None:
        if not self.imus.is_due(now):
            return None
        r = self.imus.read(self.twin.data)
        self._latest = ImuSample(r.quat_wxyz, r.time, float(now), r.time, r.index)
        return self._latest

    def latest(self) -> ImuSample | None:
        return self._latest

    def close(self) -> None:
        pass


#: The robot moves while any point of its capsules is faster than this [m/s] (``contact_while_moving``).
MOVING_POINT_SPEED = 0.01
#: Time step [s] over which the coworker's closest point is followed for its speed.
_POINT_STEP = 1e-4


def point_speed_bound(model: RobotModel, q, qd, reach: np.ndarray | None = None) -> float:
    """An upper bound [m/s] of the speed of every point of the robot's capsules at joint speeds ``qd``.

    A point of capsule c is ``p = a + s (b - a) + r u`` (s in [0, 1], u a unit vector fixed in the
    link); joint i moves it at most ``|qd_i|`` times its distance from joint i's axis, which is at
    most ``R[c, i] + r`` (``R`` from :func:`safecobot.safety.braking.swept_reach`, valid in every
    configuration), so ``|dp/dt| <= sum_i |qd_i| (R[c, i] + r_c)``. ``reach`` is ``R`` precomputed by a
    caller that asks every tick; ``q`` is not needed by this bound (kept for the signature).
    """
    del q  # the bound holds in every configuration
    R = swept_reach(model) if reach is None else reach
    w = np.abs(np.asarray(qd, float))
    radii = model.capsule_pack[:, 7]  # (k, 8): link, start, end, radius
    return float(np.max(R @ w + radii * w.sum())) if R.size else 0.0


#: The shield's declared S_p inputs the ground truth keeps each tick (record evidence columns).
DECLARED = ("t_r", "t_s", "b", "v_r", "c", "z_d", "z_r")
#: Seed offset of the empty cell's scanner (the laser background's scans).
EMPTY_CELL_SEED = 1000


class WorldTruth:
    """The twin world's ground truth, one row per :meth:`observe` (the controller never sees it).

    Columns (lists): ``t`` [s], ``tcp`` (3,) [m], ``d_true`` [m] (robot-coworker, signed capsule
    distance), ``r1``/``r2`` (3,) closest points on robot / coworker [m], ``speed`` TCP speed [m/s],
    ``point_speed`` bound of the fastest robot point's speed [m/s] (:func:`point_speed_bound`),
    ``v_h_true`` the coworker's speed towards the robot at the closest pair [m/s] (its closest axis
    point followed as a material point of its capsule over the last :data:`_POINT_STEP`, along the
    pair's normal: no jump when the closest pair changes),
    ``moving`` (``point_speed`` above :data:`MOVING_POINT_SPEED`), ``d_fixture`` [m] (robot-fixtures,
    empty without fixtures); points in the robot base frame.
    """

    COLUMNS = ("t", "tcp", "d_true", "r1", "r2", "speed", "point_speed", "moving", "v_h_true", "d_fixture")

    def __init__(self, world: TwinWorld, columns: tuple[str, ...] = (), *, closing_speed: bool = True) -> None:
        self.world = world
        model = world.model
        base = world.spec.twin.layout.robot_base()
        self.base = np.asarray(base, float)
        self.shift = np.concatenate([base, base, [0.0]])
        self.pair = geometry.PairwiseQuery(len(model.capsules), len(world.coworker.capsule_table(0.0)))
        static = fixtures(world.spec)
        self.fixtures = geometry.PairwiseQuery(len(model.capsules), len(static)) if len(static) else None
        if self.fixtures is not None:
            self.fixtures.b[:] = static
        self.cols: dict[str, list] = {k: [] for k in (*self.COLUMNS, *columns)}
        self._before = np.empty_like(self.pair.b)  # the coworker's capsules a moment earlier
        #: Whether ``v_h_true`` is computed (the shielded runs' metric needs it; it costs a coworker pose).
        self.closing_speed = bool(closing_speed)
        self._reach = swept_reach(model)

    def observe(self) -> None:
        """Append the row of the twin's current state."""
        twin, model, c = self.world.twin, self.world.model, self.cols
        t = twin.time()
        q, qd = twin.joint_positions(), twin.joint_velocities()
        if self.fixtures is not None:
            kinematics.capsule_table(model, q, out=self.fixtures.a)
            c["d_fixture"].append(self.fixtures.run().distance)
        kinematics.capsule_table(model, q, out=self.pair.a)
        self.pair.a += self.shift
        t_h = t - twin.period  # the pose the physics has
        self.world.coworker.capsule_table(t_h, out=self.pair.b)
        res = self.pair.run()
        if self.closing_speed:
            c["v_h_true"].append(self._closing_speed(t_h, res))
        c["t"].append(t)
        c["tcp"].append(kinematics.tcp_pose(model, q)[:3, 3])
        c["d_true"].append(res.distance)
        c["r1"].append(res.point_a - self.base)
        c["r2"].append(res.point_b - self.base)
        c["speed"].append(float(np.linalg.norm(kinematics.jacobian(model, q)[:3] @ qd)))
        v = point_speed_bound(model, q, qd, self._reach)
        c["point_speed"].append(v)
        c["moving"].append(v > MOVING_POINT_SPEED)

    def _closing_speed(self, t_h: float, res) -> float:
        """The coworker's speed [m/s] towards the robot at the closest pair of ``res`` (coworker pose at ``t_h``)."""
        j = int(res.index[1])
        cap = self.pair.b[j]
        a, axis = cap[:3], cap[3:6] - cap[:3]
        p = res.point_b
        s = float(np.clip((p - a) @ axis / max(float(axis @ axis), 1e-12), 0.0, 1.0))
        h = min(_POINT_STEP * 10.0, t_h) if t_h > 0.0 else 0.0
        if h <= 0.0:
            return 0.0
        self.world.coworker.capsule_table(t_h - h, out=self._before)
        b0 = self._before[j]
        earlier = b0[:3] + s * (b0[3:6] - b0[:3])
        return float(-((p - earlier) / h) @ res.normal)  # the normal points from the robot to the coworker

    @property
    def human(self) -> np.ndarray:
        """The coworker's true capsules (k, 7) of the newest row, base frame [m]."""
        return self.pair.b - self.shift


class TwinTruth(WorldTruth):
    """Ground-truth observer of a twin cell (called by the loop every tick, after the robot's step):
    the :class:`WorldTruth` columns plus what the loop did, ``goal`` (3,) [m], ``d_perceived`` [m],
    ``fresh`` (the loop acted on a current perception), ``active``, ``declared`` (the S_p inputs the
    shield declared in the tick's last cycle, :data:`DECLARED` of the record's evidence, NaN where it
    declared none), ``shield_mode`` and ``retreating`` of that cycle (record columns); and the twin's
    state at ``snapshots`` instants of a ``duration`` [s] run, for pictures.
    """

    def __init__(self, world: TwinWorld, snapshots: int = 0, duration: float = 0.0, *, shielded: bool = False) -> None:
        columns = ("goal", "d_perceived", "fresh", "active", "declared", "shield_mode", "retreating")
        super().__init__(world, columns, closing_speed=shielded)
        #: Keep the shield's declared S_p inputs each tick (``declared``, ``shield_mode``, ``retreating``).
        self.shielded = bool(shielded)
        self.snapshot_every = max(1, round(duration / world.twin.period / snapshots)) if snapshots else 0
        #: ``(t, qpos, mocap_pos, mocap_quat)`` of the twin at ``snapshots`` instants (for pictures).
        self.states: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []

    def __call__(self, loop) -> None:
        self.observe()
        c = self.cols
        c["goal"].append(np.array(loop.goal, float))
        c["d_perceived"].append(loop.controller.info.d_min if loop.ready else math.nan)
        c["fresh"].append(loop.ready)
        c["active"].append(loop.active)
        rec = loop.record
        if self.shielded and rec.size:
            c["declared"].append(np.array([rec.column(k)[-1] for k in DECLARED], float))
            c["shield_mode"].append(int(rec.column("shield_mode")[-1]))
            c["retreating"].append(bool(rec.column("retreating")[-1]))
        elif self.shielded:
            c["declared"].append(np.full(len(DECLARED), math.nan))
            c["shield_mode"].append(-1)
            c["retreating"].append(False)
        if self.snapshot_every and loop.k % self.snapshot_every < loop.tick_cycles:
            d = self.world.twin.data
            self.states.append((c["t"][-1], d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy()))


__all__ = [
    "DECLARED",
    "EMPTY_CELL_SEED",
    "MOVING_POINT_SPEED",
    "TIM_BEAMS",
    "WorldTruth",
    "TwinImuSource",
    "TwinScanSource",
    "TwinTruth",
    "TwinWorld",
    "build_twin_world",
    "coworker_dimensions",
    "empty_cell_scans",
    "fixtures",
    "point_speed_bound",
    "scanner_config",
    "scanner_in_base",
    "start_configuration",
    "task_start",
]
