"""The simulated coworker: anthropometric capsules driven by a seeded, scripted motion.

A :class:`Coworker` is a body (:class:`~safecobot.perception.BodyDimensions`, ANSUR II P50 man by
default) plus a script, a sequence of segments that each last a known time:

- :class:`Walk`: through waypoints at a speed, with an alternating leg gait;
- :class:`Stand`: stay, optionally turning to a heading;
- :class:`Reach`: move one wrist to a 3-D point (analytic two-link arm IK within the joint ranges);
- :class:`HoldForearmOut`: upper arm down, elbow at 90 deg, forearm held horizontally;
- :class:`LowerArm`: let one arm hang again.

The pose at time t is a pure function of t (closed-form interpolation of a compiled table), so
``capsules(t)`` can be called in any order and two coworkers with the same script and seed move
identically. The seed chooses the leading leg and the phases and frequencies of a small postural
sway of the upper body (``sway`` metres at most, 0 to switch off).

In MuJoCo each capsule is a mocap body (origin at the axis midpoint, body z along the axis) with
one capsule geom of class ``static`` (so the robot's ``robot`` geoms collide with it) and, on the
torso and arm bodies, the IMU sites of thesis sec. 3.2.2. ``apply(data, t)`` moves them.
Capsule geometry: :mod:`safecobot.perception.human_capsules` (the same functions perception uses).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from .._checks import check_out
from .._kernel_call import FLOAT, INT_OUT1, OUT1, OUT2, Kernel
from ..errors import (
    ConfigurationError,
    InputError,
    InputShapeError,
    InputTypeError,
    InputValueError,
    NonFiniteError,
    UnreachablePoseError,
)
from ..perception.anthropometry import BodyDimensions, body_dimensions
from ..perception.human_capsules import (
    ARM_ANGLE_RANGES,
    CAPSULE_NAMES,
    N_CAPSULES,
    capsule_radii,
    check_arm_angles,
    human_capsules_from_angles,
    pack_geometry,
)
from . import _coworker_kernels as _k
from .mjcf import MjcfPart

#: MuJoCo body names, in capsule order (other modules rely on them).
BODY_NAMES = tuple("human_" + n for n in CAPSULE_NAMES)
#: IMU sites: (site name, capsule index) following thesis sec. 3.2.2 (IMU 1 chest, 2-5 arms).
IMU_SITES = (
    ("imu_chest", 0),
    ("imu_upper_arm_left", 1),
    ("imu_forearm_left", 2),
    ("imu_upper_arm_right", 3),
    ("imu_forearm_right", 4),
)
SIDES = ("left", "right")

# The script's kernels through the entry points of their one signature each (a dispatcher would resolve
# 5 to 8 arguments per call, more than the evaluation itself costs).
_EVALUATE = Kernel(_k.evaluate, FLOAT, OUT2, OUT1, OUT1, OUT1)  # t, table, t0s, params, work
_CAPSULE_ROWS = Kernel(_k.capsule_rows, FLOAT, OUT2, OUT1, OUT1, OUT1, OUT1, OUT2)  # ..., radius, out
_APPLY_MOCAP = Kernel(
    _k.apply_mocap, FLOAT, OUT2, OUT1, OUT1, INT_OUT1, OUT1, OUT2, OUT2
)  # t, table, t0s, params, mocap ids, work, mocap_pos, mocap_quat


# ------------------------------------------------------------------ script segments
@dataclass(frozen=True)
class Walk:
    """Walk from the current position through ``waypoints`` (m, 2) [m, world xy] at ``speed`` [m/s].

    The heading turns towards each new leg of the path within ``turn_time`` [s]. The legs swing
    sinusoidally with the distance walked, in opposite phase; the step length is ``step_length``
    [m] rounded so that the walk ends with the legs together (a whole number of steps).
    Duration: path length / speed. Arms keep their pose.
    """

    waypoints: tuple
    speed: float = 1.0
    step_length: float = 0.6
    turn_time: float = 0.3


@dataclass(frozen=True)
class Stand:
    """Stand for ``duration`` [s]; with ``yaw`` [rad] given, turn to that heading within ``turn_time``."""

    duration: float
    yaw: float | None = None
    turn_time: float = 0.5


@dataclass(frozen=True)
class Reach:
    """Move the ``side`` wrist to ``target`` (3,) [m, world] within ``move_time``, hold until ``duration``.

    Solved when the coworker is built: the elbow hangs as low as the joint ranges allow. A target
    out of reach (farther than d3 + d4 from the shoulder or closer than the bent-elbow limit)
    raises :class:`~safecobot.errors.UnreachablePoseError`; nothing is clamped.
    """

    side: str
    target: tuple
    duration: float
    move_time: float = 1.0


@dataclass(frozen=True)
class HoldForearmOut:
    """Upper arm hanging, elbow at 90 deg, forearm horizontal at ``azimuth`` [rad] from the heading
    (counter-clockwise seen from above, within +-90 deg): a static obstacle for the robot."""

    side: str
    duration: float
    azimuth: float = 0.0
    move_time: float = 0.5


@dataclass(frozen=True)
class LowerArm:
    """Let the ``side`` arm hang straight down again within ``move_time`` [s]."""

    side: str
    duration: float
    move_time: float = 0.5


Segment = Walk | Stand | Reach | HoldForearmOut | LowerArm


# ------------------------------------------------------------------ arm inverse kinematics
def arm_angles_from_directions(u, f, side: int) -> np.ndarray:
    """Arm angles (4,) [rad] of unit upper-arm ``u`` and forearm ``f`` directions in the body frame.

    Inverse of :func:`~safecobot.perception.arm_directions` (body frame: x heading, y left, z up;
    side 0 left, 1 right). Ranges are not checked here.
    """
    s = 1.0 - 2.0 * side
    ab = math.asin(max(-1.0, min(1.0, s * u[1])))
    fl = math.atan2(u[0], -u[2]) if math.hypot(u[0], u[2]) > 1e-12 else 0.0
    n0 = np.array([math.cos(fl), 0.0, math.sin(fl)])
    ce = max(-1.0, min(1.0, float(np.dot(u, f))))
    el = math.acos(ce)
    if math.sin(el) < 1e-9:
        return np.array([fl, ab, el, 0.0])
    w = (f - ce * u) / math.sin(el)
    ro = math.atan2(float(np.dot(w, np.cross(u, n0))), float(np.dot(w, n0)))
    return np.array([fl, ab, el, ro])


def _in_range(a: np.ndarray) -> bool:
    return bool(np.all(a >= ARM_ANGLE_RANGES[:, 0] - 1e-9) and np.all(a <= ARM_ANGLE_RANGES[:, 1] + 1e-9))


def reach_arm_angles(dims: BodyDimensions, torso_xy, yaw: float, side: str, target) -> np.ndarray:
    """Arm angles (4,) [rad] that put the ``side`` wrist at ``target`` (3,) [m, world].

    Analytic two-link IK: the elbow angle follows from the shoulder-target distance (law of
    cosines, ``|p|^2 = d3^2 + d4^2 + 2 d3 d4 cos(elbow)``); the elbow then lies on a circle about
    the shoulder-target line. Swivel angles are tried from "elbow lowest" outwards in 5 deg steps;
    the first whose angles lie in :data:`~safecobot.perception.ARM_ANGLE_RANGES` is returned.

    Raises
    ------
    UnreachablePoseError
        Target farther than ``d3 + d4`` or nearer than the elbow-flexion limit allows, or no swivel
        within the joint ranges.
    """
    k = _side_index(side, InputValueError)
    t = _finite(target, (3,), "target")
    zero = np.zeros((2, 4))
    caps = human_capsules_from_angles(dims, torso_xy, yaw, zero)
    shoulder = caps.start[1 + 2 * k]
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    p = Rz.T @ (t - shoulder)  # body frame
    d3, d4 = dims.d3, dims.d4
    dist = float(np.linalg.norm(p))
    el_max = ARM_ANGLE_RANGES[2, 1]
    near = math.sqrt(d3 * d3 + d4 * d4 + 2.0 * d3 * d4 * math.cos(el_max))
    if dist > d3 + d4 + 1e-12 or dist < near - 1e-12:
        raise UnreachablePoseError(
            f"{side} wrist target {t.tolist()} is {dist:.4f} m from the shoulder {shoulder.round(4).tolist()}; "
            f"reachable distances are [{near:.4f}, {d3 + d4:.4f}] m for this body"
        )
    e = p / dist
    cb = max(-1.0, min(1.0, (d3 * d3 + dist * dist - d4 * d4) / (2.0 * d3 * dist)))
    sb = math.sqrt(1.0 - cb * cb)
    down = np.array([0.0, 0.0, -1.0])
    m0 = down - np.dot(down, e) * e
    if np.linalg.norm(m0) < 1e-9:  # target straight above or below: elbow outwards
        out = np.array([0.0, 1.0 - 2.0 * k, 0.0])
        m0 = out - np.dot(out, e) * e
    m0 /= np.linalg.norm(m0)
    m1 = np.cross(e, m0)
    for step in range(37):
        for sign in (1.0,) if step in (0, 36) else (1.0, -1.0):
            sw = sign * math.radians(5.0 * step)
            m = math.cos(sw) * m0 + math.sin(sw) * m1
            elbow = d3 * (cb * e + sb * m)
            u = elbow / d3
            f = (p - elbow) / d4
            f /= np.linalg.norm(f)
            a = arm_angles_from_directions(u, f, k)
            if _in_range(a):
                return np.clip(a, ARM_ANGLE_RANGES[:, 0], ARM_ANGLE_RANGES[:, 1])
    raise UnreachablePoseError(
        f"{side} wrist target {t.tolist()} is within reach but no elbow position "
        "keeps the arm angles inside ARM_ANGLE_RANGES"
    )


# ------------------------------------------------------------------ helpers
def _side_index(side, error: type[Exception] = ConfigurationError) -> int:
    if side not in SIDES:
        raise error(f"side must be 'left' or 'right', got {side!r}")
    return SIDES.index(side)


def _finite(x, shape, name) -> np.ndarray:
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be numeric, got {type(x).__name__}") from None
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
        raise InputShapeError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} holds NaN or infinite values")
    return a


def _setting(x, shape, name) -> np.ndarray:
    """:func:`_finite` for a setting of the coworker or its script: ConfigurationError for any bad value."""
    try:
        return _finite(x, shape, name)
    except InputError as exc:
        raise ConfigurationError(str(exc)) from None


def _positive(x, name, allow_zero=False) -> float:
    v = float(_setting(x, (), name))
    if v < 0.0 or (v == 0.0 and not allow_zero):
        raise ConfigurationError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {v}")
    return v


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ------------------------------------------------------------------ the coworker
class Coworker:
    """A scripted coworker in the world frame (z up, floor z = 0, metres, seconds).

    Parameters
    ----------
    dimensions : BodyDimensions, optional
        Default ``body_dimensions(50, "male")``.
    script : sequence of Walk, Stand, Reach, HoldForearmOut, LowerArm
        Played from t = 0; after its end the last pose is held.
    seed : int
        Picks the leading leg and the sway's frequencies (0.1-0.4 Hz) and phases.
    start : (x, y, yaw)
        Initial torso position [m] and heading [rad]; default 1.5 m in front of the table on +x,
        facing the robot.
    sway : float
        Largest postural sway of torso and arms [m] per axis (0 = none).

    Raises
    ------
    ConfigurationError
        Empty or malformed script (non-positive durations or speeds, unknown side, zero-length walk,
        waypoints that are not finite (m, 2) points, an azimuth beyond +-pi/2), or a bad ``start``,
        ``sway`` or ``seed``.
    UnreachablePoseError
        A reach target out of the arm's reach.
    InputTypeError
        ``dimensions`` is not a :class:`~safecobot.perception.BodyDimensions`.
    """

    body_names = BODY_NAMES

    def __init__(
        self,
        dimensions: BodyDimensions | None = None,
        script=(),
        seed: int = 0,
        *,
        start=(1.5, 0.0, math.pi),
        sway: float = 0.01,
    ) -> None:
        self.dimensions = body_dimensions() if dimensions is None else dimensions
        if not isinstance(self.dimensions, BodyDimensions):
            raise InputTypeError(f"dimensions must be a BodyDimensions, got {type(self.dimensions).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ConfigurationError(f"seed must be an int, got {type(seed).__name__}")
        self.seed = int(seed)
        self.script = tuple(script)
        if not self.script:
            raise ConfigurationError("script must hold at least one segment")
        self.sway = _positive(sway, "sway", allow_zero=True)
        s0 = _setting(start, (3,), "start (x [m], y [m], yaw [rad])")
        self._geom = pack_geometry(self.dimensions)
        self.radius = capsule_radii(self.dimensions)
        self._half = 0.5 * self._initial_lengths()
        rng = np.random.default_rng(self.seed)
        self._lead = float(rng.choice([-1.0, 1.0]))
        sw = np.zeros(_k.SWAY_LEN)
        for ax in range(2):
            amp = rng.uniform(0.5, 1.0, 3)
            amp *= self.sway / amp.sum()
            sw[9 * ax : 9 * ax + 9] = np.column_stack(
                [amp, 2 * np.pi * rng.uniform(0.1, 0.4, 3), rng.uniform(0, 2 * np.pi, 3)]
            ).ravel()
        self._params = np.concatenate([self._geom, sw, [self._lead]])
        self._table = self._compile(float(s0[0]), float(s0[1]), float(s0[2]))
        self._t0s = np.ascontiguousarray(self._table[:, _k.C_T0])
        self.duration = float(self._table[-1, _k.C_T1])
        self._work = np.zeros(_k.WORK_LEN)
        w = self._work
        self._start = w[_k.W_START : _k.W_END].reshape(N_CAPSULES, 3)
        self._end = w[_k.W_END : _k.W_FRAMES].reshape(N_CAPSULES, 3)
        self._frames = w[_k.W_FRAMES : _k.W_DIRS].reshape(N_CAPSULES, 3, 3)
        self._angles = w[_k.W_ANGLES : _k.W_LEGS].reshape(2, 4)
        self._legs = w[_k.W_LEGS : _k.WORK_LEN]
        self._bound: tuple | None = None  # (data, mocap ids, mocap_pos view, mocap_quat view)

    def _initial_lengths(self) -> np.ndarray:
        c = human_capsules_from_angles(self.dimensions, (0.0, 0.0), 0.0, np.zeros((2, 4)))
        return np.linalg.norm(c.end - c.start, axis=1)

    # -------------------------------------------------------------- script compilation
    def _compile(self, x: float, y: float, yaw: float) -> np.ndarray:
        rows: list[np.ndarray] = []
        t = 0.0
        arms = np.zeros((2, 4))

        def row(dur, x1, y1, dyaw, turn, s0=0.0, speed=0.0, amp=0.0, step=0.0, move=0.0, a1=None):
            r = np.zeros(_k.NCOL)
            r[[_k.C_T0, _k.C_T1, _k.C_X0, _k.C_Y0, _k.C_X1, _k.C_Y1]] = t, t + dur, x, y, x1, y1
            r[[_k.C_YAW0, _k.C_DYAW, _k.C_TURN, _k.C_S0, _k.C_SPEED]] = yaw, dyaw, min(turn, dur), s0, speed
            r[[_k.C_LEG_AMP, _k.C_STEP, _k.C_MOVE]] = amp, step, min(move, dur)
            r[_k.C_A0 : _k.C_A0 + 8] = arms.ravel()
            r[_k.C_A1 : _k.C_A1 + 8] = (arms if a1 is None else a1).ravel()
            rows.append(r)

        for i, seg in enumerate(self.script):
            where = f"script[{i}] ({type(seg).__name__})"
            if isinstance(seg, Walk):
                wp = _setting(seg.waypoints, (None, 2), f"{where}.waypoints")
                speed = _positive(seg.speed, f"{where}.speed")
                step = _positive(seg.step_length, f"{where}.step_length")
                turn = _positive(seg.turn_time, f"{where}.turn_time", allow_zero=True)
                pts = np.vstack([[x, y], wp])
                legs = np.linalg.norm(np.diff(pts, axis=0), axis=1)
                total = float(legs.sum())
                if total <= 1e-9:
                    raise ConfigurationError(f"{where}: the path has zero length")
                if step >= 2.0 * self.dimensions.leg_length:
                    raise ConfigurationError(
                        f"{where}.step_length must be < 2 leg lengths ({2.0 * self.dimensions.leg_length:.3f} m), "
                        f"got {step} m"
                    )
                n_steps = max(1, round(total / step))
                step_eff = total / n_steps
                amp = math.asin(min(step_eff / (2.0 * self.dimensions.leg_length), math.sin(np.deg2rad(45.0))))
                s = 0.0
                for (x1, y1), length in zip(pts[1:], legs):
                    if length <= 1e-9:
                        continue
                    dur = length / speed
                    head = math.atan2(y1 - y, x1 - x)
                    dyaw = _wrap(head - yaw)
                    row(dur, x1, y1, dyaw, turn, s0=s, speed=speed, amp=amp, step=step_eff)
                    t, x, y, yaw, s = t + dur, float(x1), float(y1), yaw + dyaw, s + length
            elif isinstance(seg, Stand):
                dur = _positive(seg.duration, f"{where}.duration")
                turn = _positive(seg.turn_time, f"{where}.turn_time", allow_zero=True)
                dyaw = 0.0 if seg.yaw is None else _wrap(float(_setting(seg.yaw, (), f"{where}.yaw")) - yaw)
                row(dur, x, y, dyaw, turn)
                t, yaw = t + dur, yaw + dyaw
            elif isinstance(seg, (Reach, HoldForearmOut, LowerArm)):
                k = _side_index(seg.side)
                dur = _positive(seg.duration, f"{where}.duration")
                move = _positive(seg.move_time, f"{where}.move_time")
                a1 = arms.copy()
                if isinstance(seg, Reach):
                    target = _setting(seg.target, (3,), f"{where}.target")
                    a1[k] = reach_arm_angles(self.dimensions, (x, y), yaw, seg.side, target)
                elif isinstance(seg, HoldForearmOut):
                    az = float(_setting(seg.azimuth, (), f"{where}.azimuth"))
                    if abs(az) > math.pi / 2 + 1e-12:
                        raise ConfigurationError(f"{where}.azimuth must lie within +-pi/2 rad, got {az}")
                    a1[k] = (0.0, 0.0, math.pi / 2, -az)  # humeral rotation -az turns the forearm by +az
                else:
                    a1[k] = 0.0
                check_arm_angles(a1)
                row(dur, x, y, 0.0, 0.0, move=move, a1=a1)
                t, arms = t + dur, a1
            else:
                raise ConfigurationError(
                    f"{where}: unknown segment type {type(seg).__name__}; "
                    "use Walk, Stand, Reach, HoldForearmOut, LowerArm"
                )
        return np.ascontiguousarray(np.vstack(rows))

    # -------------------------------------------------------------- evaluation
    @staticmethod
    def _time(t) -> float:
        tf = float(t) if type(t) is float else float(_finite(t, (), "t"))
        if not math.isfinite(tf):
            raise NonFiniteError(f"t must be finite, got {t}")
        if tf < 0.0:
            raise InputValueError(f"t must be >= 0 s, got {tf}")
        return tf

    def _eval(self, t) -> None:
        _EVALUATE.entry(self._time(t), self._table, self._t0s, self._params, self._work)

    def capsule_table(self, t: float, out: np.ndarray | None = None) -> np.ndarray:
        """Capsules at time t [s] as a table (7, 7): world-frame start (3), end (3), radius [m].

        The layout of ``PairwiseQuery.b``: pass ``out=query.b`` to fill a distance query in place
        (a few microseconds; rows in :data:`BODY_NAMES` order).
        """
        out = np.empty((N_CAPSULES, 7)) if out is None else check_out(out, (N_CAPSULES, 7))
        _CAPSULE_ROWS.entry(self._time(t), self._table, self._t0s, self._params, self._work, self.radius, out)
        return out

    def capsules(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Capsules at time t [s] (>= 0; the last pose is held after ``duration``).

        Returns
        -------
        start, end : ndarray, shape (7, 3)
            Axis end points in the world frame [m], rows in :data:`BODY_NAMES` order.
        radius : ndarray, shape (7,)
            [m].
        """
        self._eval(t)
        return self._start.copy(), self._end.copy(), self.radius.copy()

    def frames(self, t: float) -> np.ndarray:
        """Segment frames (7, 3, 3) at time t: world from body, z along the capsule axis."""
        self._eval(t)
        return self._frames.copy()

    def arm_angles(self, t: float) -> np.ndarray:
        """Arm angles (2, 4) [rad] at time t (rows left, right; see ``perception.arm_directions``)."""
        self._eval(t)
        return self._angles.copy()

    def leg_swing(self, t: float) -> np.ndarray:
        """Leg swing angles (2,) [rad] at time t, left and right (forwards positive)."""
        self._eval(t)
        return self._legs.copy()

    # -------------------------------------------------------------- MuJoCo
    def mjcf_part(self) -> MjcfPart:
        """Mocap bodies, capsule geoms (class ``static``) and IMU sites, posed at t = 0."""
        self._eval(0.0)
        from ..kinematics.rotations import quaternion_wxyz_from_matrix as quat

        chest_z = self.dimensions.chest_height - 0.5 * (self._start[0, 2] + self._end[0, 2])
        # Sites carry the segment frame (the body frame: z along the axis; torso x forward, y left);
        # the IMU frame of sec. 3.2.2 inside it (chest: x down, z out of the chest = RotY(+90 deg);
        # arms: x along the segment = RotY(-90 deg)) is the mounting that sim.imus applies.
        imu = {0: [("imu_chest", (self.radius[0], 0.0, chest_z))]}  # chest surface at chest height
        for name, c in IMU_SITES[1:]:
            s = 1.0 if "left" in name else -1.0
            imu[c] = [(name, (0.0, -s * self.radius[c], 0.0))]  # outer surface at mid-segment
        lines = []
        for c, body in enumerate(BODY_NAMES):
            pos = 0.5 * (self._start[c] + self._end[c])
            q = quat(self._frames[c])
            lines.append(f'    <body name={quoteattr(body)} mocap="true" pos="{_v(pos)}" quat="{_v(q)}">')
            lines.append(
                f'      <geom name={quoteattr(body)} class="static" type="capsule"'
                f' size="{self.radius[c]:.17g} {self._half[c]:.17g}" rgba="0.2 0.5 0.9 0.7"/>'
            )
            for name, p in imu.get(c, []):
                lines.append(f'      <site name={quoteattr(name)} pos="{_v(p)}" size="0.01"/>')
            lines.append("    </body>")
        return MjcfPart(worldbody="\n".join(lines))

    def _bind(self, data) -> tuple:
        import mujoco

        model = data.model
        ids = np.empty(N_CAPSULES, dtype=np.int64)
        for c, name in enumerate(BODY_NAMES):
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if b < 0 or model.body_mocapid[b] < 0:
                raise InputValueError(
                    f"the MuJoCo model of data has no mocap body {name!r}: build the cell with Coworker.mjcf_part()"
                )
            ids[c] = model.body_mocapid[b]
        self._bound = (data, ids, data.mocap_pos, data.mocap_quat)
        return self._bound

    def kernel_args(self, data) -> tuple:
        """The compiled script and ``data``'s mocap views, in the order ``_coworker_kernels.apply_mocap``
        takes them after t: (table, t0s, params, mocap ids, work, mocap_pos, mocap_quat).

        For loops that move the coworker from compiled code (``TwinRobot`` does, every cycle).
        """
        b = self._bound
        if b is None or b[0] is not data:
            b = self._bind(data)
        return self._table, self._t0s, self._params, b[1], self._work, b[2], b[3]

    def apply(self, data, t: float) -> None:
        """Move the coworker's mocap bodies in ``data`` (``mujoco.MjData``) to the pose at time t [s].

        Writes ``mocap_pos`` (axis midpoints) and ``mocap_quat`` (w, x, y, z; body z along the axis).
        A few microseconds after the first call (body ids and mocap views are looked up once per ``data``); call
        ``mujoco.mj_forward`` or ``mj_step`` afterwards as usual.
        """
        b = self._bound
        if b is None or b[0] is not data:
            b = self._bind(data)
        _APPLY_MOCAP.entry(self._time(t), self._table, self._t0s, self._params, b[1], self._work, b[2], b[3])


#: Laps around the cell's robot table, 1.2 m from its centre (the table is 1.2 m x 1.2 m), from
#: and back to the default start 1.5 m in front of it [m, world xy].
TABLE_LAP = ((1.2, 1.2), (-1.2, 1.2), (-1.2, -1.2), (1.2, -1.2), (1.5, 0.0))


def table_laps(duration: float, speed: float = 1.0) -> tuple:
    """A script of enough laps of :data:`TABLE_LAP` at ``speed`` [m/s], each followed by 1 s facing
    the robot, to fill ``duration`` [s] (start the coworker at the default start)."""
    lap_length = math.dist((1.5, 0.0), TABLE_LAP[0]) + sum(math.dist(a, b) for a, b in itertools.pairwise(TABLE_LAP))
    laps = max(1, math.ceil(float(duration) / (lap_length / _positive(speed, "speed") + 1.0)))
    return (Walk(TABLE_LAP, speed=speed), Stand(1.0, yaw=math.pi)) * laps


def _v(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


__all__ = [
    "Coworker",
    "Walk",
    "Stand",
    "Reach",
    "HoldForearmOut",
    "LowerArm",
    "Segment",
    "BODY_NAMES",
    "TABLE_LAP",
    "table_laps",
    "IMU_SITES",
    "reach_arm_angles",
    "arm_angles_from_directions",
]
