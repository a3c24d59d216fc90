"""Motion generation for KST point-to-point moves: jerk-limited profiles (ruckig) and Cartesian paths.

Pure computation on SI quantities (m, rad, s): the simulated server plays these trajectories on the
twin with the timing a Sunrise controller would give, and the client uses the same path geometry
for the moves KST runs on the PC side (arcs, ellipses).

* :func:`plan_joint_ptp` - synchronized, time-optimal, jerk-limited joint PTP (``ptp``).
* :func:`plan_line` / :func:`plan_circle` - Cartesian ``lin`` / ``circ``: a jerk-limited profile
  along the path, orientation interpolated from start to end (slerp), joints by tracking inverse
  kinematics at the control period. Paths that would exceed a joint speed are slowed down to fit;
  paths that leave the joint limits or the workspace are refused.
* :func:`plan_stop` - a jerk-limited stop from the current joint state (a break condition fired).
* :func:`line_duration` / :func:`circle_duration` - the nominal duration of a ``lin`` / ``circ``
  (its path profile before any slow-down), for the client's motion-wait bound.
* :func:`relative_target`, :func:`circle_through`, :func:`arc_frames`, :func:`ellipse_poses` - geometry.

Acceleration and jerk limits are not in KUKA's data sheet; :data:`JOINT_ACC_PER_SPEED` and
:data:`JOINT_JERK_PER_ACC` (and the Cartesian ones) are conservative choices made here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...errors import InfeasiblePathError, InputShapeError, InputValueError, JointLimitError, UnreachablePoseError
from ...kinematics import tcp_pose, tcp_pose_and_jacobian
from ...kinematics.rotations import rotation_vector
from ...robots.model import RobotModel

#: Joint acceleration limit = this x the joint speed limit [1/s] (reaches full speed in 0.4 s).
JOINT_ACC_PER_SPEED = 2.5
#: Joint jerk limit = this x the acceleration limit [1/s].
JOINT_JERK_PER_ACC = 10.0
#: Cartesian acceleration [m/s^2] and jerk [m/s^3] limits along a path.
CART_ACC, CART_JERK = 1.0, 10.0
#: Orientation speed [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] limits along a path.
ROT_SPEED, ROT_ACC, ROT_JERK = 1.0, 2.0, 20.0
#: Largest Cartesian speed a path may ask for [m/s].
MAX_CART_SPEED = 1.0
#: Inverse-kinematics tracking tolerances [m], [rad].
_IK_TOL_P, _IK_TOL_O = 1e-7, 1e-7


class Trajectory:
    """Joint positions over time: ``duration`` [s] and ``sample(t)`` -> (n,) [rad] (held at the end)."""

    duration: float
    target: np.ndarray

    def sample(self, t: float) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


class RuckigTrajectory(Trajectory):
    """A ruckig trajectory (joint PTP or stop)."""

    def __init__(self, traj, n: int, target: np.ndarray) -> None:
        self._traj, self.n = traj, n
        self.duration = float(traj.duration)
        self.target = np.asarray(target, dtype=float)

    def sample(self, t: float) -> np.ndarray:
        if t >= self.duration:
            return self.target.copy()
        p, _, _ = self._traj.at_time(max(0.0, t))
        return np.asarray(p, dtype=float)


class SampledTrajectory(Trajectory):
    """Joint positions sampled every ``dt`` (rows), linearly interpolated between samples."""

    def __init__(self, qs: np.ndarray, dt: float) -> None:
        self.qs = np.asarray(qs, dtype=float)
        self.dt = float(dt)
        self.duration = (len(self.qs) - 1) * self.dt
        self.target = self.qs[-1].copy()

    def sample(self, t: float) -> np.ndarray:
        if t >= self.duration:
            return self.target.copy()
        x = max(0.0, t) / self.dt
        i = min(int(x), len(self.qs) - 2)  # t / dt may round up to the last sample just before the end
        f = x - i
        return (1.0 - f) * self.qs[i] + f * self.qs[i + 1]


def _calculate(inp, n: int, what: str):
    """Ruckig's ``calculate`` -> (result, trajectory). Ruckig fails numerically on a few boundary cases
    (e.g. a 1-D profile with v = 10, a = 50, j = 500 computed as 9.999999999999995, ...); those are
    retried with every limit 1e-9, then 1e-6, then 1e-3 smaller (a profile as much slower)."""
    from ruckig import Ruckig, RuckigError
    from ruckig import Trajectory as RTrajectory

    limits = (list(inp.max_velocity), list(inp.max_acceleration), list(inp.max_jerk))
    for shrink in (0.0, 1e-9, 1e-6, 1e-3):
        if shrink:
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = ([x * (1.0 - shrink) for x in lim] for lim in limits)
        traj = RTrajectory(n)
        try:
            return Ruckig(n).calculate(inp, traj), traj
        except RuckigError:
            continue
    raise InfeasiblePathError(f"ruckig could not plan the {what}")


def _check_rel(rel: float) -> float:
    rel = float(rel)
    if not 0.0 < rel <= 1.0:  # NaN fails too
        raise InputValueError(f"relative joint speed must lie in (0, 1], got {rel}")
    return rel


def _check_within_limits(model: RobotModel, q: np.ndarray, what: str) -> None:
    bad = np.flatnonzero((q < model.q_min) | (q > model.q_max))
    if bad.size:
        j = bad[0]
        raise JointLimitError(
            f"{what}: joint {j + 1} at {q[j]:.6g} rad is outside [{model.q_min[j]:.6g}, {model.q_max[j]:.6g}]"
        )


def plan_joint_ptp(model: RobotModel, q0, q1, rel_vel: float) -> RuckigTrajectory:
    """Phase-synchronized (straight in joint space) jerk-limited joint PTP from rest at ``q0`` to rest at ``q1`` [rad].

    Speed limit ``rel_vel * qd_max`` (Sunrise's ``setJointVelocityRel``), acceleration and jerk
    scaled the same way from :data:`JOINT_ACC_PER_SPEED`, :data:`JOINT_JERK_PER_ACC`.

    Raises
    ------
    JointLimitError
        If ``q1`` lies outside the joint limits.
    """
    from ruckig import InputParameter, Result, Synchronization

    rel = _check_rel(rel_vel)
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    _check_within_limits(model, q1, "PTP target")
    n = model.n
    vmax = rel * model.qd_max
    amax = JOINT_ACC_PER_SPEED * vmax
    inp = InputParameter(n)
    inp.current_position = q0.tolist()
    inp.target_position = q1.tolist()
    inp.max_velocity = vmax.tolist()
    inp.max_acceleration = amax.tolist()
    inp.max_jerk = (JOINT_JERK_PER_ACC * amax).tolist()
    inp.synchronization = Synchronization.Phase  # a straight line in joint space, as Sunrise's ptp
    result, traj = _calculate(inp, n, "joint PTP")
    if result not in (Result.Working, Result.Finished):
        raise InfeasiblePathError(f"ruckig could not plan the joint PTP ({result})")
    return RuckigTrajectory(traj, n, q1)


def plan_stop(model: RobotModel, q, qd, qdd=None, rel: float = 1.0) -> RuckigTrajectory:
    """Jerk-limited stop (to zero velocity and acceleration) from joint state (q, qd, qdd)."""
    from ruckig import ControlInterface, InputParameter

    n = model.n
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    qdd = np.zeros(n) if qdd is None else np.asarray(qdd, dtype=float)
    vmax = model.qd_max
    amax = JOINT_ACC_PER_SPEED * vmax * max(rel, 0.5)
    inp = InputParameter(n)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity = q.tolist(), np.clip(qd, -vmax, vmax).tolist()
    inp.current_acceleration = np.clip(qdd, -amax, amax).tolist()
    inp.target_velocity, inp.target_acceleration = [0.0] * n, [0.0] * n
    inp.max_velocity, inp.max_acceleration = vmax.tolist(), amax.tolist()
    inp.max_jerk = (JOINT_JERK_PER_ACC * amax).tolist()
    _, traj = _calculate(inp, n, "stop")
    end, _, _ = traj.at_time(traj.duration)
    return RuckigTrajectory(traj, n, np.asarray(end, dtype=float))


def path_profile(duration_hint_limits: tuple[float, float, float]):
    """1-D jerk-limited profile of a path parameter s from 0 to 1 at rest: returns (duration, s(t))."""
    from ruckig import InputParameter

    v, a, j = duration_hint_limits
    inp = InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    _, traj = _calculate(inp, 1, "path profile")

    def s_of(t: float) -> float:
        if t >= traj.duration:
            return 1.0
        return float(traj.at_time(max(0.0, t))[0][0])

    return float(traj.duration), s_of


def _exp_so3(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    if th < 1e-12:
        return np.eye(3)
    k = w / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def axis_rotation(axis, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) of ``angle`` [rad] about the unit vector ``axis``."""
    a = np.asarray(axis, dtype=float)
    return _exp_so3(a / np.linalg.norm(a) * angle)


def _track(model: RobotModel, q0: np.ndarray, poses, dt: float, what: str) -> np.ndarray:
    """Joint samples following ``poses`` (iterable of 4x4) from ``q0`` by Newton steps on the pose error."""
    qs = [q0.copy()]
    q = q0.copy()
    lam2 = 1e-8
    for k, T_t in enumerate(poses):
        for _ in range(20):
            T, J = tcp_pose_and_jacobian(model, q)
            e = np.empty(6)
            e[:3] = T_t[:3, 3] - T[:3, 3]
            e[3:] = rotation_vector(T_t[:3, :3] @ T[:3, :3].T)
            if np.linalg.norm(e[:3]) < _IK_TOL_P and np.linalg.norm(e[3:]) < _IK_TOL_O:
                break
            q = q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
        else:
            raise UnreachablePoseError(
                f"{what}: the path point at t = {(k + 1) * dt:.3f} s cannot be reached "
                f"(position error {np.linalg.norm(e[:3]):.3g} m; a singularity or out of "
                "the workspace)"
            )
        if ((q < model.q_min) | (q > model.q_max)).any():
            j = int(np.flatnonzero((q < model.q_min) | (q > model.q_max))[0])
            raise JointLimitError(
                f"{what}: the path needs joint {j + 1} at {q[j]:.4g} rad at t = {(k + 1) * dt:.3f} s, "
                f"outside [{model.q_min[j]:.4g}, {model.q_max[j]:.4g}]"
            )
        qs.append(q.copy())
    return np.array(qs)


@dataclass(frozen=True)
class _Path:
    """A Cartesian path: pose(s) for s in [0, 1], its length [m] and rotation angle [rad]."""

    pose_at: Callable[[float], np.ndarray]
    length: float
    angle: float


def check_reach(model: RobotModel, p, what: str) -> None:
    """Refuse a TCP position (3,) [m] farther from the shoulder than the stretched arm reaches."""
    shoulder = np.array([0.0, 0.0, float(model.d[0])])
    reach = float(np.abs(model.d[1:]).sum() + np.abs(model.a).sum() + np.linalg.norm(model.tcp_offset[:3, 3]))
    dist = float(np.linalg.norm(np.asarray(p, dtype=float) - shoulder))
    if dist > reach:
        raise UnreachablePoseError(
            f"{what}: the target is {dist:.3f} m from the shoulder, beyond the arm's reach of {reach:.3f} m"
        )


def _check_speed(speed: float, what: str) -> float:
    speed = float(speed)
    if not 0.0 < speed <= MAX_CART_SPEED:  # NaN fails too
        raise InputValueError(
            f"{what}: Cartesian speed must lie in (0, {MAX_CART_SPEED}] m/s, got {speed} "
            "(the KST wire takes mm/s; this API takes m/s)"
        )
    return speed


def _profile_limits(path: _Path, speed: float, scale: float) -> tuple[float, float, float]:
    """Speed, acceleration and jerk limits of the path parameter s (0 -> 1) [1/s, 1/s^2, 1/s^3]: the
    tighter of the translation's (``speed``, :data:`CART_ACC`, :data:`CART_JERK`) and the rotation's
    (:data:`ROT_SPEED`, :data:`ROT_ACC`, :data:`ROT_JERK`), all scaled by ``scale``."""
    lims = []
    for extent, v, a, j in ((path.length, speed, CART_ACC, CART_JERK), (path.angle, ROT_SPEED, ROT_ACC, ROT_JERK)):
        if extent > 1e-9:
            lims.append((v * scale / extent, a * scale / extent, j * scale / extent))
    v, a, j = (min(x[i] for x in lims) for i in range(3))
    return v, a, j


def _is_empty(path: _Path) -> bool:
    return path.length < 1e-9 and path.angle < 1e-9


def _plan_path(model: RobotModel, q0, path: _Path, speed: float, dt: float, what: str) -> SampledTrajectory:
    speed = _check_speed(speed, what)
    q0 = np.asarray(q0, dtype=float)
    if _is_empty(path):
        return SampledTrajectory(np.array([q0, q0]), dt)
    scale = 1.0
    for _ in range(4):  # slow down until every joint speed fits
        duration, s_of = path_profile(_profile_limits(path, speed, scale))
        k = max(1, math.ceil(duration / dt))
        poses = [path.pose_at(s_of(i * dt)) for i in range(1, k + 1)]
        qs = _track(model, q0, poses, dt, what)
        ratio = float(np.max(np.abs(np.diff(qs, axis=0)) / (model.qd_max * dt)))
        if ratio <= 0.98:
            return SampledTrajectory(qs, dt)
        scale *= 0.95 / ratio
    raise JointLimitError(
        f"{what}: the path needs joint speeds above the limits even when slowed down "
        f"{1 / scale:.1f} times (it passes too close to a singularity)"
    )


def _path_duration(path: _Path, speed: float, what: str) -> float:
    """Duration [s] of the path's profile before any slow-down (what :func:`_plan_path` tries first)."""
    speed = _check_speed(speed, what)
    if _is_empty(path):
        return 0.0
    duration, _ = path_profile(_profile_limits(path, speed, 1.0))
    return duration


def _interp_rotation(R0: np.ndarray, R1: np.ndarray):
    w = rotation_vector(R1 @ R0.T)
    return (lambda s: _exp_so3(s * w) @ R0), float(np.linalg.norm(w))


def _line_path(model: RobotModel, q0, T_end) -> _Path:
    q0 = np.asarray(q0, dtype=float)
    T0 = tcp_pose(model, q0)
    T_end = np.asarray(T_end, dtype=float)
    check_reach(model, T_end[:3, 3], "lin")
    rot, angle = _interp_rotation(T0[:3, :3], T_end[:3, :3])
    p0, p1 = T0[:3, 3].copy(), T_end[:3, 3].copy()

    def pose_at(s: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot(s)
        T[:3, 3] = p0 + s * (p1 - p0)
        return T

    return _Path(pose_at, float(np.linalg.norm(p1 - p0)), angle)


def plan_line(model: RobotModel, q0, T_end, speed: float, dt: float = 1e-3) -> SampledTrajectory:
    """``lin``: straight line of the TCP from its pose at ``q0`` to ``T_end`` (4, 4) [m] at ``speed`` [m/s]."""
    return _plan_path(model, q0, _line_path(model, q0, T_end), speed, dt, "lin")


def line_duration(model: RobotModel, q0, T_end, speed: float) -> float:
    """Nominal duration [s] of :func:`plan_line` (the same path and profile, before the slow-down that
    a joint above its speed limit would need: that only lengthens it), without inverse kinematics."""
    return _path_duration(_line_path(model, q0, T_end), speed, "lin")


def relative_target(T0, offset, frame: str) -> np.ndarray:
    """Target pose (4, 4) of a relative line from ``T0`` by ``offset`` (3,) [m] in the base frame
    (``frame="base"``, KST ``...RelBase``) or the TCP frame (``"tool"``, ``...RelEEF``), orientation kept."""
    if frame not in ("base", "tool"):
        raise InputValueError(f"frame must be 'base' or 'tool', got {frame!r}")
    T = np.array(T0, dtype=float)
    d = np.asarray(offset, dtype=float).reshape(3)
    T[:3, 3] += d if frame == "base" else T[:3, :3] @ d
    return T


def circle_through(p0, p1, p2) -> tuple[np.ndarray, float, np.ndarray, float]:
    """Circle through three points, travelled p0 -> p1 -> p2: (centre (3,), radius, unit normal (3,)
    about which the travel turns positively, angle from p0 to p2 in (0, 2 pi)).

    Raises
    ------
    InputShapeError
        If the points are (nearly) collinear or coincide.
    """
    p0, p1, p2 = (np.asarray(p, dtype=float) for p in (p0, p1, p2))
    a, b = p1 - p0, p2 - p0
    n = np.cross(a, b)
    nn = float(np.linalg.norm(n))
    if nn < 1e-9 * max(1e-6, float(np.linalg.norm(a) * np.linalg.norm(b))) or nn < 1e-12:
        raise InputShapeError(
            "circle: the start, via and end points are collinear or coincide; no circle passes through them"
        )
    n /= nn
    # centre = p0 + x a + y b with |c - p0| = |c - p1| = |c - p2|
    A = np.array([[a @ a, a @ b], [a @ b, b @ b]])
    xy = np.linalg.solve(A, 0.5 * np.array([a @ a, b @ b]))
    c = p0 + xy[0] * a + xy[1] * b
    r = float(np.linalg.norm(p0 - c))
    u, v = (p0 - c) / r, np.cross(n, (p0 - c) / r)
    phi = math.atan2((p2 - c) @ v, (p2 - c) @ u) % (2 * math.pi)
    return c, r, n, phi


def _circle_path(model: RobotModel, q0, T_via, T_end) -> _Path:
    q0 = np.asarray(q0, dtype=float)
    T0 = tcp_pose(model, q0)
    T_via, T_end = np.asarray(T_via, dtype=float), np.asarray(T_end, dtype=float)
    check_reach(model, T_via[:3, 3], "circ")
    check_reach(model, T_end[:3, 3], "circ")
    c, r, n, phi = circle_through(T0[:3, 3], T_via[:3, 3], T_end[:3, 3])
    rot, angle = _interp_rotation(T0[:3, :3], T_end[:3, :3])
    d0 = T0[:3, 3] - c

    def pose_at(s: float) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot(s)
        T[:3, 3] = c + axis_rotation(n, s * phi) @ d0
        return T

    return _Path(pose_at, r * phi, angle)


def plan_circle(model: RobotModel, q0, T_via, T_end, speed: float, dt: float = 1e-3) -> SampledTrajectory:
    """``circ``: circular arc of the TCP from its pose at ``q0`` through ``T_via`` to ``T_end``
    (positions; the orientation goes from the start's to the end's, as Sunrise's default)."""
    return _plan_path(model, q0, _circle_path(model, q0, T_via, T_end), speed, dt, "circ")


def circle_duration(model: RobotModel, q0, T_via, T_end, speed: float) -> float:
    """Nominal duration [s] of :func:`plan_circle` (as :func:`line_duration` for :func:`plan_line`)."""
    return _path_duration(_circle_path(model, q0, T_via, T_end), speed, "circ")


def arc_frames(T0, theta: float, centre, axis) -> tuple[np.ndarray, np.ndarray]:
    """Via and end frames (4, 4) of an arc of ``theta`` [rad] about ``axis`` through ``centre`` [m],
    starting at T0; orientation kept (KST ``movePTPArc_AC``)."""
    T0 = np.asarray(T0, dtype=float)
    theta = float(theta)
    if not 1e-6 < abs(theta) < 2 * math.pi:
        raise InputValueError(f"arc angle must satisfy 0 < |theta| < 2 pi rad, got {theta}")
    c = np.asarray(centre, dtype=float)
    k = np.asarray(axis, dtype=float)
    if k.shape != (3,) or c.shape != (3,) or np.linalg.norm(k) < 1e-9:
        raise InputShapeError("arc centre and axis must be 3-vectors, the axis non-zero")
    out = []
    for ang in (0.5 * theta, theta):
        T = T0.copy()
        T[:3, 3] = c + axis_rotation(k, ang) @ (T0[:3, 3] - c)
        out.append(T)
    return out[0], out[1]


PLANE_AXES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def ellipse_poses(T0, semi_axes, plane: str, speed: float, dt: float) -> list[np.ndarray]:
    """TCP poses every ``dt`` along one full ellipse in a base-frame plane ("xy", "xz", "yz") that starts
    and ends at T0: semi-axes (a, b) [m] along the plane's first and second axis, centre at T0 - a e1,
    orientation kept, a jerk-limited profile with peak path speed ``speed`` [m/s]."""
    if plane not in PLANE_AXES:
        raise InputValueError(f"plane must be one of {sorted(PLANE_AXES)}, got {plane!r}")
    a, b = (float(x) for x in semi_axes)
    if not (a > 0 and b > 0):
        raise InputValueError(f"ellipse semi-axes must be > 0 m, got ({a}, {b})")
    speed = float(speed)
    if not 0 < speed <= MAX_CART_SPEED:
        raise InputValueError(f"ellipse speed must lie in (0, {MAX_CART_SPEED}] m/s, got {speed}")
    T0 = np.asarray(T0, dtype=float)
    i, j = PLANE_AXES[plane]
    c = T0[:3, 3].copy()
    c[i] -= a
    rmax = max(a, b)
    two_pi = 2 * math.pi
    duration, s_of = path_profile((speed / (rmax * two_pi), CART_ACC / (rmax * two_pi), CART_JERK / (rmax * two_pi)))
    poses = []
    for k in range(1, max(1, math.ceil(duration / dt)) + 1):
        ph = two_pi * s_of(k * dt)
        T = T0.copy()
        T[:3, 3] = c
        T[i, 3] += a * math.cos(ph)
        T[j, 3] += b * math.sin(ph)
        poses.append(T)
    return poses


def track_poses(model: RobotModel, q0, poses, dt: float, what: str = "path") -> np.ndarray:
    """Joint samples (k + 1, n) following TCP ``poses`` from ``q0`` (inverse kinematics by tracking);
    refused (typed error) if a sample leaves the joint limits or needs a joint above its speed limit."""
    q0 = np.asarray(q0, dtype=float)
    qs = _track(model, q0, poses, dt, what)
    if len(qs) > 1:
        ratio = np.abs(np.diff(qs, axis=0)) / (model.qd_max * dt)
        if ratio.max() > 1.0:
            k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            raise JointLimitError(
                f"{what}: joint {j + 1} would need {ratio[k, j]:.2f} x its speed limit at "
                f"t = {(k + 1) * dt:.3f} s; slow the path down"
            )
    return qs


__all__ = [
    "Trajectory",
    "RuckigTrajectory",
    "SampledTrajectory",
    "plan_joint_ptp",
    "plan_stop",
    "plan_line",
    "plan_circle",
    "line_duration",
    "circle_duration",
    "relative_target",
    "circle_through",
    "arc_frames",
    "ellipse_poses",
    "track_poses",
    "axis_rotation",
    "path_profile",
    "PLANE_AXES",
    "MAX_CART_SPEED",
    "check_reach",
    "JOINT_ACC_PER_SPEED",
    "JOINT_JERK_PER_ACC",
]
