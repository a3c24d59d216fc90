"""What the page shows at one instant, as plain arrays (no viser here; :mod:`.view` draws it).

:class:`CellFrame` holds the robot's capsules and the coworker's (``(k, 7)`` tables: start (3),
end (3), radius [m], robot base frame, the layout of :func:`safecobot.kinematics.capsule_table`),
the nominal and taught TCP paths (``(p, 3)`` [m]), the minimum-distance segment (``(2, 3)``: robot
point, coworker point), the safety zone (a sphere: centre (3) and radius [m]), the TCP pose and a
dict of key metrics. :func:`cell_frame` builds one from the joints and checks every array;
:func:`capsule_pose` gives the cylinder placement a renderer needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import kinematics
from ...errors import InputShapeError, InputValueError, NonFiniteError


def _table(a, name: str) -> np.ndarray:
    a = np.zeros((0, 7)) if a is None else np.asarray(a, dtype=float)
    if a.ndim == 1 and a.size % 7 == 0:
        a = a.reshape(-1, 7)
    if a.ndim != 2 or a.shape[1] != 7:
        raise InputShapeError(f"{name} must be a (k, 7) capsule table (start, end, radius), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} contains NaN or inf")
    if (a[:, 6] < 0).any():
        raise InputValueError(f"{name}: capsule radii must be >= 0 m")
    return a


def _points(a, name: str) -> np.ndarray:
    a = np.zeros((0, 3)) if a is None else np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputShapeError(f"{name} must be a (p, 3) array of points [m], got shape {a.shape}")
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name} contains NaN or inf")
    return a


@dataclass(frozen=True)
class SafetyZone:
    """A spherical safety zone: ``center`` (3,) [m] (base frame) and ``radius`` [m]."""

    center: tuple
    radius: float

    def __post_init__(self) -> None:
        c = np.asarray(self.center, dtype=float)
        if c.shape != (3,):
            raise InputShapeError(f"zone center must be a 3-vector [m], got {self.center!r}")
        if not np.isfinite(c).all():
            raise NonFiniteError(f"zone center must be finite, got {self.center!r}")
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise InputValueError(f"zone radius must be a finite length > 0 m, got {self.radius}")
        object.__setattr__(self, "center", tuple(float(v) for v in c))
        object.__setattr__(self, "radius", float(self.radius))


@dataclass(frozen=True)
class CellFrame:
    """One instant of the cell (see the module docstring); build it with :func:`cell_frame`."""

    t: float
    robot: np.ndarray
    tcp: np.ndarray
    human: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    nominal_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    taught_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    distance_segment: np.ndarray | None = None
    zone: SafetyZone | None = None
    metrics: dict = field(default_factory=dict)


def min_distance_segment(robot: np.ndarray, human: np.ndarray) -> tuple[float, np.ndarray] | None:
    """Smallest surface distance [m] between any robot and coworker capsule and the segment (2, 3)
    between the closest surface points (robot side first); None without a coworker capsule."""
    from ... import geometry

    if len(robot) == 0 or len(human) == 0:
        return None
    best: tuple[float, np.ndarray | None] = (math.inf, None)
    for a in robot:
        for b in human:
            r = geometry.capsule_distance(a[0:3], a[3:6], a[6], b[0:3], b[3:6], b[6])
            if r.distance < best[0]:
                pa = r.point_1 + a[6] * r.normal
                pb = r.point_2 - b[6] * r.normal
                best = (float(r.distance), np.array([pa, pb], dtype=float))
    distance, segment = best
    return None if segment is None else (distance, segment)


def cell_frame(
    model,
    q,
    *,
    t: float = 0.0,
    human=None,
    nominal_path=None,
    taught_path=None,
    distance_segment=None,
    zone: SafetyZone | None = None,
    metrics: dict | None = None,
) -> CellFrame:
    """A checked :class:`CellFrame` of ``model`` at joints ``q`` (n,) [rad].

    Without ``distance_segment`` and with coworker capsules, the minimum-distance segment and
    ``metrics["min_distance_m"]`` are computed here.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (model.n,):
        raise InputShapeError(f"q must have shape ({model.n},), got {q.shape}")
    if not np.isfinite(q).all():
        raise NonFiniteError("q contains NaN or inf")
    if not math.isfinite(t):
        raise NonFiniteError(f"t must be finite, got {t}")
    robot = kinematics.capsule_table(model, q)
    human = _table(human, "human")
    metrics = dict(metrics or {})
    for k, v in metrics.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise NonFiniteError(f"metric {k!r} is {v}")
    if distance_segment is None:
        found = min_distance_segment(robot, human)
        if found is not None:
            metrics.setdefault("min_distance_m", found[0])
            distance_segment = found[1]
    else:
        distance_segment = np.asarray(distance_segment, dtype=float)
        if distance_segment.shape != (2, 3):
            raise InputShapeError(f"distance_segment must be a (2, 3) array [m], got shape {distance_segment.shape}")
        if not np.isfinite(distance_segment).all():
            raise NonFiniteError("distance_segment contains NaN or inf")
    return CellFrame(
        float(t),
        robot,
        kinematics.tcp_pose(model, q),
        human,
        _points(nominal_path, "nominal_path"),
        _points(taught_path, "taught_path"),
        distance_segment,
        zone,
        metrics,
    )


def capsule_pose(start, end) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre (3,), orientation (w, x, y, z) turning +z onto start -> end, and axis length [m].

    The orientation is the shortest-arc rotation from +z (a cylinder is symmetric about its axis,
    so the turn about it is free): q = (1 + z_z, -z_y, z_x, 0) normalised, half a turn about x for
    an axis pointing down. Scalar arithmetic: the page redraws every capsule 25 times a second on
    the robot's thread.
    """
    p0, p1 = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    center = 0.5 * (p0 + p1)
    ax, ay, az = float(p1[0] - p0[0]), float(p1[1] - p0[1]), float(p1[2] - p0[2])
    length = math.sqrt(ax * ax + ay * ay + az * az)
    if length < 1e-12:
        return center, np.array([1.0, 0.0, 0.0, 0.0]), 0.0
    zx, zy, zz = ax / length, ay / length, az / length
    w = 1.0 + zz
    if w < 1e-9:  # pointing straight down
        return center, np.array([0.0, 1.0, 0.0, 0.0]), length
    n = math.sqrt(w * w + zy * zy + zx * zx)
    return center, np.array([w / n, -zy / n, zx / n, 0.0]), length


def metrics_markdown(frame: CellFrame, extra: dict | None = None) -> str:
    """The metrics panel's text: time, TCP position and every metric (SI units in the names)."""
    p = frame.tcp[:3, 3]
    lines = [
        "| metric | value |",
        "|---|---|",
        f"| t [s] | {frame.t:.3f} |",
        f"| TCP x, y, z [m] | {p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f} |",
    ]
    for k, v in {**frame.metrics, **(extra or {})}.items():
        val = f"{v:.4g}" if isinstance(v, float) else str(v)
        lines.append(f"| {k} | {val} |")
    return "\n".join(lines)


__all__ = ["CellFrame", "SafetyZone", "cell_frame", "capsule_pose", "min_distance_segment", "metrics_markdown"]
