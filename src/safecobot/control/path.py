"""Off-line task paths for the EEF: straight segments, each with a speed and an avoidance flag (Fig. 3.22).

A :class:`TaskPath` is the nominal path of thesis sec. 3.3.3/3.3.6.3: connected straight
segments in the robot base frame, each flagged collision-avoidance active (the "CA paths", green
in Fig. 3.22) or not (the working path where the robot inserts trim clips). The
:class:`~safecobot.control.TaskStateMachine` moves the goal point along it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _settings
from ..errors import ConfigurationError, InputTypeError

#: Largest gap allowed between one segment's end and the next one's start [m].
CONNECT_TOLERANCE = 1e-6
#: Shortest segment [m].
MIN_LENGTH = 1e-9


@dataclass(frozen=True, eq=False)
class Segment:
    """One straight piece of a task path.

    Attributes
    ----------
    start, end : ndarray, shape (3,)
        End points, robot base frame [m].
    speed : float or None
        Speed of the goal point along this segment [m/s], > 0; None takes the path's speed.
    avoidance : bool
        Collision avoidance active on this segment (Alg. 3.4 "CA path"); False: the robot tracks
        the segment without repulsion (the goal keeps moving while the human is near, unless the
        state machine is told to pause there too).
    name : str
        Optional label (reports).

    A path is a setting of the task: bad values raise :class:`~safecobot.errors.ConfigurationError`.
    """

    start: np.ndarray
    end: np.ndarray
    speed: float | None = None
    avoidance: bool = True
    name: str = ""

    def __post_init__(self) -> None:
        start = _settings.array("segment start", self.start, (3,)).copy()
        end = _settings.array("segment end", self.end, (3,)).copy()
        start.flags.writeable = end.flags.writeable = False
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        if self.speed is not None:
            object.__setattr__(
                self, "speed", _settings.number("segment speed [m/s]", self.speed, low=0.0, low_open=True)
            )
        object.__setattr__(self, "avoidance", bool(self.avoidance))
        # computed once: the state machine and the path's length read them every cycle
        length = float(np.linalg.norm(end - start))
        object.__setattr__(self, "_length", length)
        if length >= MIN_LENGTH:
            direction = (end - start) / length
            direction.flags.writeable = False
            object.__setattr__(self, "_direction", direction)
        if self.length < MIN_LENGTH:
            raise ConfigurationError(f"segment {self.name or ''} from {start.tolist()} to {end.tolist()} has no length")

    @property
    def length(self) -> float:
        """[m]."""
        return self._length  # type: ignore[attr-defined]

    @property
    def direction(self) -> np.ndarray:
        """Unit vector start -> end (a new array)."""
        return self._direction.copy()  # type: ignore[attr-defined]

    def point_at(self, s: float) -> np.ndarray:
        """Point at arc length s in [0, length] from the start [m]."""
        return self.start + min(max(s, 0.0), self._length) * self._direction  # type: ignore[attr-defined]


class TaskPath:
    """Connected straight segments with speeds and avoidance flags.

    Parameters
    ----------
    segments : sequence of Segment
        In order; each must start where the previous one ends (within 1 µm).
    speed : float
        Speed of the goal point on segments without their own [m/s] (default 0.1).
    """

    def __init__(self, segments, speed: float = 0.1) -> None:
        segs = tuple(segments)
        if not segs:
            raise ConfigurationError("a task path needs at least one segment")
        for s in segs:
            if not isinstance(s, Segment):
                raise InputTypeError(f"task path segments must be Segment instances, got {type(s).__name__}")
        speed = _settings.number("path speed [m/s]", speed, low=0.0, low_open=True)
        for i in range(len(segs) - 1):
            gap = float(np.linalg.norm(segs[i + 1].start - segs[i].end))
            if gap > CONNECT_TOLERANCE:
                raise ConfigurationError(
                    f"segment {i + 1} starts {gap:.3g} m away from the end of segment {i};"
                    " a task path must be connected"
                )
        self.segments = segs
        self.speed = float(speed)

    @classmethod
    def from_points(cls, points, *, speeds=None, avoidance=None, speed: float = 0.1) -> TaskPath:
        """The path through ``points`` (m+1, 3) [m], with per-segment ``speeds`` (m,) and ``avoidance`` flags (m,).

        ``speeds`` entries may be None (path speed); ``avoidance`` defaults to all True.
        """
        P = _settings.array("points", points, (None, 3))
        m = P.shape[0] - 1
        if m < 1:
            raise ConfigurationError(f"points must hold at least two points, got {P.shape[0]}")
        speeds = [None] * m if speeds is None else list(speeds)
        avoidance = [True] * m if avoidance is None else list(avoidance)
        if len(speeds) != m or len(avoidance) != m:
            raise ConfigurationError(
                f"{m} segments need {m} speeds and {m} avoidance flags, got {len(speeds)} and {len(avoidance)}"
            )
        return cls([Segment(P[i], P[i + 1], speeds[i], avoidance[i]) for i in range(m)], speed=speed)

    def __len__(self) -> int:
        return len(self.segments)

    def __getitem__(self, i: int) -> Segment:
        return self.segments[i]

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(sum(s._length for s in self.segments))

    def speed_of(self, i: int) -> float:
        """Goal speed on segment i [m/s]."""
        s = self.segments[i].speed
        return self.speed if s is None else s

    @property
    def start(self) -> np.ndarray:
        """First point [m]."""
        return self.segments[0].start.copy()

    @property
    def end(self) -> np.ndarray:
        """Last point [m]."""
        return self.segments[-1].end.copy()

    def __repr__(self) -> str:
        flags = "".join("A" if s.avoidance else "-" for s in self.segments)
        return f"TaskPath({len(self)} segments, {self.length:.3f} m, avoidance {flags})"


__all__ = ["Segment", "TaskPath", "CONNECT_TOLERANCE"]
