"""Geometric paths q(s) for time-optimal parametrisation: joint-space splines and Cartesian lines/arcs.

A path maps the path parameter s in [0, s_end] (dimensionless unless stated) to joint positions;
:meth:`JointPath.evaluate` gives q, q' = dq/ds and q'' = d^2q/ds^2 (eqs. 5.51, 5.52), which is all
the planner needs. Cartesian paths are solved for joint positions by inverse kinematics at
``samples`` points (each seeded with the previous solution, so the redundancy moves smoothly) and
interpolated by a cubic spline in s.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from .._checks import as_float_array, finite_array, finite_scalar, pose_matrix
from ..errors import (
    InputShapeError,
    InputTypeError,
    InputValueError,
    JointLimitError,
    NonFiniteError,
    UnreachablePoseError,
)
from ..robots.model import RobotModel

#: Largest joint step allowed between consecutive IK samples of a Cartesian path [rad]: more means
#: the solver jumped to another branch of the redundancy.
MAX_IK_STEP = 0.25
#: Tolerances of the IK samples of Cartesian paths [m], [rad].
IK_POSITION_TOL = 1e-6
IK_ORIENTATION_TOL = 1e-5


class JointPath:
    """A C2 cubic-spline joint path through waypoints.

    Parameters
    ----------
    waypoints : array_like, shape (k, n)
        Joint positions [rad], k >= 2.
    s : array_like, shape (k,), optional
        Strictly increasing path parameter of each waypoint; default ``linspace(0, 1, k)``.
    bc_type : str
        End conditions of ``scipy.interpolate.CubicSpline``: "not-a-knot" (default; toppra's
        ``SplineInterpolator`` uses the same), "natural" or "clamped" (q' = 0 at both ends).
    model : RobotModel, optional
        When given, every waypoint and the spline at 10 points per knot interval are checked
        against the joint position limits (:class:`JointLimitError`).
    """

    def __init__(self, waypoints, s=None, bc_type: str = "not-a-knot", model: RobotModel | None = None) -> None:
        wp = finite_array(waypoints, (None, None), "waypoints")
        if wp.shape[0] < 2:
            raise InputShapeError(f"waypoints must hold at least 2 rows (k, n), got {wp.shape}")
        k = wp.shape[0]
        ss = np.linspace(0.0, 1.0, k) if s is None else finite_array(s, (k,), "s")
        if np.any(np.diff(ss) <= 0.0):
            i = int(np.flatnonzero(np.diff(ss) <= 0.0)[0])
            raise InputValueError(
                f"s must be strictly increasing, got s[{i + 1}] = {ss[i + 1]:g} after s[{i}] = {ss[i]:g}"
            )
        if bc_type not in ("not-a-knot", "natural", "clamped"):
            raise InputValueError(f"bc_type must be 'not-a-knot', 'natural' or 'clamped', got {bc_type!r}")
        self.waypoints = wp
        self.s_knots = ss
        self.bc_type = bc_type
        self.dof = wp.shape[1]
        self._spline = CubicSpline(ss, wp, axis=0, bc_type=bc_type)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        if model is not None:
            if not isinstance(model, RobotModel):
                raise InputTypeError(f"model must be a RobotModel or None, got {type(model).__name__}")
            if model.n != self.dof:
                raise InputShapeError(f"waypoints have {self.dof} joints, the model {model.n}")
            dense = self._spline(np.linspace(ss[0], ss[-1], 10 * (k - 1) + 1))
            bad = (dense < model.q_min - 1e-12) | (dense > model.q_max + 1e-12)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                raise JointLimitError(
                    f"the path leaves joint {j + 1}'s range [{model.q_min[j]:.4g}, "
                    f"{model.q_max[j]:.4g}] rad (q = {dense[i, j]:.4g})"
                )

    @property
    def s_start(self) -> float:
        return float(self.s_knots[0])

    @property
    def s_end(self) -> float:
        return float(self.s_knots[-1])

    def grid(self, points: int) -> np.ndarray:
        """``points`` uniformly spaced values of s over the path (points >= 2)."""
        if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
            raise InputValueError(f"points must be an int >= 2, got {points!r}")
        return np.linspace(self.s_start, self.s_end, int(points))

    def evaluate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q(s), q'(s), q''(s), each (N, n) for s of shape (N,) [rad, rad/unit s, rad/unit s^2]."""
        s = np.atleast_1d(as_float_array(s, "s"))
        if s.ndim != 1:
            raise InputShapeError(f"s must be 1-D, got shape {s.shape}")
        if not np.isfinite(s).all():
            raise NonFiniteError("s holds NaN or infinite values")
        tol = 1e-9 * (1.0 + abs(self.s_end))
        if s.size and (s.min() < self.s_start - tol or s.max() > self.s_end + tol):
            raise InputValueError(f"s must lie in [{self.s_start:g}, {self.s_end:g}], got [{s.min():g}, {s.max():g}]")
        s = np.clip(s, self.s_start, self.s_end)
        return (
            np.ascontiguousarray(self._spline(s)),
            np.ascontiguousarray(self._d1(s)),
            np.ascontiguousarray(self._d2(s)),
        )

    def __call__(self, s) -> np.ndarray:
        return self.evaluate(s)[0]


def _ik_path(model: RobotModel, poses: np.ndarray, q_start, s: np.ndarray) -> JointPath:
    from ..kinematics import inverse

    q = np.empty((len(poses), model.n))
    prev = as_float_array(q_start, "q_start")
    if prev.shape != (model.n,):
        raise InputShapeError(f"q_start must have shape ({model.n},), got {prev.shape}")
    for i, T in enumerate(poses):
        try:
            res = inverse(
                model,
                T,
                prev,
                restarts=0,
                max_iterations=200,
                position_tolerance=IK_POSITION_TOL,
                orientation_tolerance=IK_ORIENTATION_TOL,
                raise_on_failure=True,
            )
        except UnreachablePoseError as exc:
            raise UnreachablePoseError(
                f"Cartesian path sample {i} of {len(poses)} is not reachable: {exc}", getattr(exc, "result", None)
            ) from None
        if i and np.abs(res.q - prev).max() > MAX_IK_STEP:
            raise UnreachablePoseError(
                f"inverse kinematics jumped {np.abs(res.q - prev).max():.3g} rad between "
                f"samples {i - 1} and {i}: use more samples or another start",
                res,
            )
        q[i] = res.q
        prev = res.q
    return JointPath(q, s=s, model=model)


def line_path(model: RobotModel, start_pose, end_pose, q_start, samples: int = 21) -> JointPath:
    """Straight TCP line from ``start_pose`` to ``end_pose`` (4, 4, base frame [m]), orientation by slerp.

    ``q_start`` (n,) seeds the inverse kinematics at the start. s is the TCP's arc length [m]
    (orientation-only moves: the rotation angle [rad]).
    """
    T0 = pose_matrix(start_pose, "start_pose")
    T1 = pose_matrix(end_pose, "end_pose")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InputValueError(f"samples must be an int >= 2, got {samples!r}")
    length = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    rots = Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]]))
    angle = float((rots[0].inv() * rots[1]).magnitude())
    scale = length if length > 1e-9 else angle
    if scale <= 1e-9:
        raise InputValueError("start_pose and end_pose are the same pose: the line has no length")
    f = np.linspace(0.0, 1.0, int(samples))
    R = Slerp([0.0, 1.0], rots)(f).as_matrix()
    poses = np.tile(np.eye(4), (len(f), 1, 1))
    poses[:, :3, :3] = R
    poses[:, :3, 3] = T0[:3, 3] + f[:, None] * (T1[:3, 3] - T0[:3, 3])
    return _ik_path(model, poses, q_start, f * scale)


def arc_path(model: RobotModel, start_pose, center, axis, angle: float, q_start, samples: int = 31) -> JointPath:
    """Circular TCP arc: ``start_pose``'s position turned by ``angle`` [rad] about ``axis`` through ``center``.

    The TCP orientation turns with the arc (the tool keeps its attitude relative to the radius).
    s is the TCP's arc length [m].
    """
    T0 = pose_matrix(start_pose, "start_pose")
    c = finite_array(center, (3,), "center")
    ax = finite_array(axis, (3,), "axis")
    if np.linalg.norm(ax) < 1e-12:
        raise InputValueError("axis must be a non-zero vector")
    ax = ax / np.linalg.norm(ax)
    angle = finite_scalar(angle, "angle")
    if abs(angle) < 1e-9:
        raise InputValueError(f"angle must be non-zero [rad], got {angle}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InputValueError(f"samples must be an int >= 2, got {samples!r}")
    r = T0[:3, 3] - c
    radius = float(np.linalg.norm(r - ax * (ax @ r)))
    if radius < 1e-6:
        raise InputValueError("the start point lies on the axis: the arc has no radius")
    f = np.linspace(0.0, 1.0, int(samples))
    rot = Rotation.from_rotvec(np.outer(f * angle, ax)).as_matrix()
    poses = np.tile(np.eye(4), (len(f), 1, 1))
    poses[:, :3, :3] = rot @ T0[:3, :3]
    poses[:, :3, 3] = c + (rot @ r)
    return _ik_path(model, poses, q_start, f * radius * abs(angle))
