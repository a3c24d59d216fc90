"""Real twin scenes for the laser-perception tests: the iiwa cell, the TiM-like scanner, coworkers.

Every scene is a :class:`~safecobot.sim.TwinRobot` (1 kHz physics, the robot holding its home
pose) with the scanner's visual site, furniture boxes from :class:`~safecobot.sim.CellLayout`
and one or two scripted coworkers. Ground truth comes from ``Coworker.capsules``: the torso axis
(capsule row 0) on the floor, expressed in the robot base frame.

Two coworkers: :class:`Coworker` names its MuJoCo bodies ``human_*`` (fixed), so the second one
is added as a copy of its MJCF part with the names prefixed (``human2_*``, ``human2_imu_*``) and
moved by a twin hook that writes the same mocap poses ``Coworker.apply`` would (axis midpoints,
body z along the axis). The first coworker stays the twin's own (moved in the compiled loop).

Timing: ``TwinRobot.step`` moves the coworker to the cycle's time t and then steps the physics,
so after a step ``data.time`` is t + dt while the geoms (and hence the scan) show time t. The
truth is therefore taken at ``scan.time - dt``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

import safecobot as sc
from safecobot.kinematics.rotations import quaternion_wxyz_from_matrix
from safecobot.sim import (
    Box,
    CellLayout,
    Coworker,
    LaserScanner,
    MjcfPart,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)
from safecobot.sim.coworker import BODY_NAMES

ROBOT = sc.robots.iiwa14()
SCANNER = ScannerConfig()  # (0.63, 0.63, 0.30) m, yaw pi/4, 811 beams, sigma 20 mm


def scanner_in_base(cfg: ScannerConfig = SCANNER, layout: CellLayout = CellLayout()) -> tuple[float, float, float]:
    """Scanner pose (x, y, yaw) in the robot base frame (base axes parallel to the world's)."""
    base = layout.robot_base()
    return (cfg.position[0] - base[0], cfg.position[1] - base[1], cfg.yaw)


def at_range(distance: float, bearing_deg: float = 0.0, cfg: ScannerConfig = SCANNER) -> np.ndarray:
    """World xy of the point ``distance`` [m] from the scanner at ``bearing_deg`` from its middle beam."""
    a = cfg.yaw + math.radians(bearing_deg)
    return np.array(cfg.position[:2]) + distance * np.array([math.cos(a), math.sin(a)])


def facing_scanner(xy, cfg: ScannerConfig = SCANNER) -> float:
    """Heading [rad] of a coworker at world ``xy`` who faces the scanner."""
    return math.atan2(cfg.position[1] - xy[1], cfg.position[0] - xy[0])


#: Furniture at leg height (world frame, metres): a table with four 7 cm square legs and a
#: chair with four 4 cm legs, 2-3 m from the scanner, plus a 10 cm pipe. Table-leg sized boxes
#: pass the leg-width test, so without a background model they look like pairs of legs.
FURNITURE = (
    Box((1.80, 2.40, 0.36), (0.035, 0.035, 0.36), "table_leg_1"),
    Box((2.40, 2.40, 0.36), (0.035, 0.035, 0.36), "table_leg_2"),
    Box((1.80, 2.90, 0.36), (0.035, 0.035, 0.36), "table_leg_3"),
    Box((2.40, 2.90, 0.36), (0.035, 0.035, 0.36), "table_leg_4"),
    Box((2.60, 1.45, 0.22), (0.02, 0.02, 0.22), "chair_leg_1"),
    Box((3.00, 1.45, 0.22), (0.02, 0.02, 0.22), "chair_leg_2"),
    Box((2.60, 1.85, 0.22), (0.02, 0.02, 0.22), "chair_leg_3"),
    Box((3.00, 1.85, 0.22), (0.02, 0.02, 0.22), "chair_leg_4"),
    Box((0.80, 2.80, 0.50), (0.05, 0.05, 0.50), "pipe"),
)


class ExtraCoworker:
    """A further coworker in a twin: renamed copy of its MJCF part, moved by a twin hook."""

    def __init__(self, coworker: Coworker, prefix: str = "human2_") -> None:
        self.coworker, self.prefix = coworker, prefix
        self.names = tuple(prefix + n[len("human_") :] for n in BODY_NAMES)
        self._ids: np.ndarray | None = None

    def mjcf_part(self) -> MjcfPart:
        xml = self.coworker.mjcf_part().worldbody
        xml = xml.replace('name="human_', f'name="{self.prefix}').replace('name="imu_', f'name="{self.prefix}imu_')
        return MjcfPart(worldbody=xml)

    def apply(self, data, t: float) -> None:
        """Hook ``hook(data, t)``: mocap poses of the capsules at time t."""
        if self._ids is None:
            m = data.model
            self._ids = np.array(
                [m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)] for n in self.names]
            )
        start, end, _ = self.coworker.capsules(t)
        frames = self.coworker.frames(t)
        data.mocap_pos[self._ids] = 0.5 * (start + end)
        for k, i in enumerate(self._ids):
            data.mocap_quat[i] = quaternion_wxyz_from_matrix(frames[k])


@dataclass
class Frame:
    """One scan with the truth at the time the geoms show."""

    scan: object  # LaserScan
    t: float  # scan time [s] (what process() gets)
    torso_base: np.ndarray  # (m, 2) true torso axes in the base frame, one row per coworker
    legs_base: np.ndarray  # (m, 2, 2) true leg axes at scanner height, base frame
    legs_hit: np.ndarray  # (m, 2) beams that hit each leg geom (ground truth of visibility)


@dataclass
class Scene:
    twin: TwinRobot
    scanner: LaserScanner
    coworkers: list
    layout: CellLayout
    cfg: ScannerConfig
    leg_geoms: list = field(default_factory=list)  # per coworker: (left id, right id)

    @property
    def pose(self) -> tuple[float, float, float]:
        return scanner_in_base(self.cfg, self.layout)

    def truth(self, t: float):
        base = self.layout.robot_base()[:2]
        h = self.cfg.position[2]
        torso, legs = [], []
        for cw in self.coworkers:
            start, end, _ = cw.capsules(t)
            torso.append(0.5 * (start[0, :2] + end[0, :2]) - base)
            two = []
            for k in (5, 6):  # leg axis point at the scan height
                s = (h - start[k, 2]) / (end[k, 2] - start[k, 2])
                two.append(start[k, :2] + s * (end[k, :2] - start[k, :2]) - base)
            legs.append(two)
        return np.array(torso).reshape(-1, 2), np.array(legs).reshape(-1, 2, 2)

    def frames(self, duration: float):
        """Scans (15 Hz) over ``duration`` seconds of simulated time, with their truth."""
        twin, scanner = self.twin, self.scanner
        dt = twin.period
        out = []
        t_end = twin.time() + duration
        while twin.time() < t_end - 1e-9:
            k = max(1, math.ceil((scanner.next_time - twin.time()) / dt - 1e-6))
            twin.step(k)
            scan = scanner.scan(twin.data)
            torso, legs = self.truth(scan.time - dt)
            hit = np.array(
                [[np.count_nonzero((scan.hit_geom == g) & (scan.ranges > 0)) for g in pair] for pair in self.leg_geoms]
            ).reshape(-1, 2)
            out.append(Frame(scan, scan.time, torso, legs, hit))
        return out


def build(
    scripts,
    starts,
    *,
    seed: int = 0,
    cfg: ScannerConfig = SCANNER,
    obstacles=(),
    scan_seed: int = 1,
    sway: float = 0.01,
) -> Scene:
    """A cell with one coworker per (script, start); ``scripts`` may be empty (an empty cell)."""
    layout = CellLayout(obstacles=tuple(obstacles))
    cws = [Coworker(script=s, seed=seed + i, start=st, sway=sway) for i, (s, st) in enumerate(zip(scripts, starts))]
    parts: list = [scanner_mjcf_part(cfg)]
    hooks = []
    extras = [ExtraCoworker(cw, f"human{i + 2}_") for i, cw in enumerate(cws[1:])]
    for e in extras:
        parts.append(e.mjcf_part())
        hooks.append(e.apply)
    twin = TwinRobot(
        ROBOT, layout, parts=tuple(parts), coworker=cws[0] if cws else None, hooks=tuple(hooks), q0=sc.robots.HOME
    )
    twin.command_joint_positions(sc.robots.HOME)
    scanner = LaserScanner(twin.mj, cfg, seed=scan_seed)
    prefixes = ["human_"] + [e.prefix for e in extras]
    leg_geoms = [
        tuple(mujoco.mj_name2id(twin.mj, mujoco.mjtObj.mjOBJ_GEOM, p + s) for s in ("leg_left", "leg_right"))
        for p in prefixes[: len(cws)]
    ]
    return Scene(twin, scanner, cws, layout, cfg, leg_geoms)


def empty_scans(k: int = 30, *, cfg: ScannerConfig = SCANNER, obstacles=(), seed: int = 7) -> np.ndarray:
    """(k, n) ranges of the cell without anybody (for ``learn_background``)."""
    scene = build((), (), cfg=cfg, obstacles=obstacles, scan_seed=seed)
    return np.array([f.scan.ranges for f in scene.frames(k / cfg.rate)])[:k]


# ---------------------------------------------------------------------------------------- scenes
def standing(distance: float, duration: float = 3.0, bearing_deg: float = 10.0, **kw) -> tuple[Scene, list]:
    """A coworker standing ``distance`` m from the scanner, facing it."""
    xy = at_range(distance, bearing_deg)
    scene = build([(Stand(duration),)], [(xy[0], xy[1], facing_scanner(xy))], **kw)
    return scene, scene.frames(duration)


def arc(distance: float, half_angle_deg: float, n: int = 9) -> tuple:
    """Waypoints on the circle of radius ``distance`` about the scanner, bearings -h .. +h."""
    return tuple(tuple(at_range(distance, b)) for b in np.linspace(-half_angle_deg, half_angle_deg, n))


def walking(distance: float, speed: float = 1.0, path_m: float = 3.0, **kw) -> tuple[Scene, list]:
    """A coworker walking at ``speed`` along an arc ``distance`` m from the scanner (at most
    ``path_m`` long and +-60 deg)."""
    half = min(math.degrees(0.5 * path_m / distance), 60.0)
    pts = arc(distance, half)
    heading = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
    scene = build([(Walk(pts[1:], speed=speed),)], [(pts[0][0], pts[0][1], heading)], **kw)
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
    return scene, scene.frames(length / speed)


def radial_with_occlusion(**kw) -> tuple[Scene, list]:
    """Walk radially in from 3.2 m to 1.5 m, stand side-on for 2 s (the far leg hidden behind the
    near one), turn and walk radially out again."""
    a, b = at_range(3.2, 10.0), at_range(1.5, 10.0)
    inwards = math.atan2(b[1] - a[1], b[0] - a[0])
    script = (Walk((tuple(b),), speed=1.0), Stand(2.0, yaw=inwards + math.pi / 2), Walk((tuple(a),), speed=1.0))
    scene = build([script], [(a[0], a[1], inwards)], **kw)
    return scene, scene.frames(scene.coworkers[0].duration)


def two_people(**kw) -> tuple[Scene, list]:
    """One coworker standing 1.5 m in front of the scanner, a second walking past behind them at
    3 m (partly hidden by the first while passing)."""
    a = at_range(1.5, 0.0)
    b0, b1 = at_range(3.0, -35.0), at_range(3.0, 35.0)
    scene = build(
        [(Stand(4.0),), (Walk((tuple(b1),), speed=1.0),)],
        [(a[0], a[1], facing_scanner(a)), (b0[0], b0[1], math.atan2(b1[1] - b0[1], b1[0] - b0[0]))],
        **kw,
    )
    return scene, scene.frames(3.5)


# ---------------------------------------------------------------------------------------- scoring
@dataclass
class Score:
    """How a pipeline did on a scene's frames (one person: row 0 of the truth)."""

    n_scans: int
    found: int  # scans with a person within MATCH_M of the truth
    found_after_start: int  # the same from scan index START on (after track confirmation)
    errors: np.ndarray  # torso error [m] of every found scan
    ids: set  # track ids that matched the person
    false_people: int  # reported people farther than MATCH_M from every coworker

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.errors**2))) if self.errors.size else math.inf

    @property
    def rate(self) -> float:
        return self.found / self.n_scans

    @property
    def rate_after_start(self) -> float:
        return self.found_after_start / max(1, self.n_scans - START)


MATCH_M = 0.3
#: Scans before a new track can be confirmed (confirm_scans = 3: reported from the third scan).
START = 2


def score(pipe, frames, who: int = 0, keep=None) -> tuple[Score, list]:
    """Run ``pipe`` over ``frames`` (those with ``keep[i]`` true, default all) and score coworker
    ``who``; returns the score and the detections."""
    errs, ids, dets = [], set(), []
    found = found_late = false = n = 0
    for i, f in enumerate(frames):
        if keep is not None and not keep[i]:
            continue
        det = pipe.process(f.scan.ranges, f.t)
        dets.append(det)
        n += 1
        best = None
        for p in det.people:
            d = np.linalg.norm(f.torso_base - p.torso_xy, axis=1)
            if d.min() > MATCH_M:
                false += 1
            elif int(np.argmin(d)) == who and (best is None or d[who] < best[0]):
                best = (d[who], p.track_id)
        if best is not None:
            found += 1
            found_late += i >= START
            errs.append(best[0])
            ids.add(best[1])
    return Score(n, found, found_late, np.array(errs), ids, false), dets
