"""A taught program: TCP poses and gripper commands in order, saved as readable JSON.

A program is a list of steps:

* :class:`MoveStep` - move the TCP to an exact pose: ``position`` (3,) [m] and orientation
  ``quaternion_wxyz`` (4,) in the robot base frame, plus the joint positions ``q`` (n,) [rad] the
  robot had when the pose was taught (the redundant iiwa's elbow, and the start of the IK);
* :class:`GripperStep` - open or close the gripper: set digital output ``output`` to ``open``
  (True = open).

File format (``version`` 1)::

    {
      "format": "safecobot-program",
      "version": 1,
      "robot": {"name": "iiwa14", "n": 7},
      "steps": [
        {"kind": "move", "name": "P1", "position": [0.5, 0.0, 0.6],
         "quaternion_wxyz": [0, 0, 1, 0], "q": [0, 0.35, 0, -1.22, 0, 0.96, 0]},
        {"kind": "gripper", "open": false, "output": 0}
      ]
    }

:func:`load_program` checks everything and raises :class:`~safecobot.errors.ProgramFileError`
naming the file and the field that is wrong.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputShapeError, NonFiniteError, ProgramFileError
from ..kinematics.rotations import matrix_from_quaternion_wxyz, quaternion_wxyz_from_matrix

FORMAT = "safecobot-program"
VERSION = 1


def _vector(value, size: int, where: str, path: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise ProgramFileError(
            f"{path or 'program'}: {where} must be a list of {size} numbers, got {value!r}", path, where
        )
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ProgramFileError(
                f"{path or 'program'}: {where}[{i}] must be a finite number, got {v!r}", path, f"{where}[{i}]"
            )
        out.append(float(v))
    return tuple(out)


@dataclass(frozen=True)
class MoveStep:
    """Move the TCP to ``position`` [m] / ``quaternion_wxyz`` (base frame); ``q`` [rad] as taught."""

    position: tuple
    quaternion_wxyz: tuple
    q: tuple
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vector(list(self.position), 3, "position", ""))
        quat = np.array(_vector(list(self.quaternion_wxyz), 4, "quaternion_wxyz", ""))
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > 1e-3:
            raise ProgramFileError(
                f"quaternion_wxyz must have unit norm (within 1e-3), got norm {norm:.6g}", "", "quaternion_wxyz"
            )
        object.__setattr__(self, "quaternion_wxyz", tuple(float(v) for v in quat / norm))
        object.__setattr__(self, "q", _vector(list(self.q), len(self.q), "q", ""))
        if not isinstance(self.name, str):
            raise ProgramFileError(f"name must be a string, got {self.name!r}", "", "name")

    @classmethod
    def from_pose(cls, T, q, name: str = "") -> MoveStep:
        """From a base -> TCP transform (4, 4) and the joint positions q (n,) [rad]."""
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4):
            raise InputShapeError(f"pose must be a (4, 4) transform, got shape {T.shape}")
        if not np.isfinite(T).all():
            raise NonFiniteError("pose must be finite")
        return cls(tuple(T[:3, 3]), tuple(quaternion_wxyz_from_matrix(T[:3, :3])), tuple(np.asarray(q, float)), name)

    def pose(self) -> np.ndarray:
        """The target as a base -> TCP transform (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = matrix_from_quaternion_wxyz(np.array(self.quaternion_wxyz))
        T[:3, 3] = self.position
        return T

    def to_dict(self) -> dict:
        return {
            "kind": "move",
            "name": self.name,
            "position": list(self.position),
            "quaternion_wxyz": list(self.quaternion_wxyz),
            "q": list(self.q),
        }


@dataclass(frozen=True)
class GripperStep:
    """Open (``open=True``) or close the gripper through digital output ``output``."""

    open: bool
    output: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.open, bool):
            raise ProgramFileError(f"open must be true or false, got {self.open!r}", "", "open")
        if isinstance(self.output, bool) or not isinstance(self.output, int) or not 0 <= self.output < 64:
            raise ProgramFileError(f"output must be an integer in [0, 63], got {self.output!r}", "", "output")

    def to_dict(self) -> dict:
        return {"kind": "gripper", "open": self.open, "output": self.output}


@dataclass(frozen=True)
class Program:
    """A taught program for a robot with ``n`` joints (``robot`` names the model, e.g. ``"iiwa14"``)."""

    steps: tuple = ()
    robot: str = ""
    n: int = 7

    def __post_init__(self) -> None:
        object.__setattr__(self, "steps", tuple(self.steps))
        for i, s in enumerate(self.steps):
            if not isinstance(s, (MoveStep, GripperStep)):
                raise ProgramFileError(
                    f"steps[{i}] must be a MoveStep or GripperStep, got {type(s).__name__}", "", f"steps[{i}]"
                )
            if isinstance(s, MoveStep) and len(s.q) != self.n:
                raise ProgramFileError(
                    f"steps[{i}].q has {len(s.q)} joints, the program's robot has {self.n}", "", f"steps[{i}].q"
                )

    def append(self, step) -> Program:
        """A new program with ``step`` appended (programs are immutable)."""
        return Program(self.steps + (step,), self.robot, self.n)

    @property
    def moves(self) -> list[MoveStep]:
        return [s for s in self.steps if isinstance(s, MoveStep)]

    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "version": VERSION,
            "robot": {"name": self.robot, "n": self.n},
            "steps": [s.to_dict() for s in self.steps],
        }


def save_program(program: Program, path) -> Path:
    """Write ``program`` to ``path`` as indented JSON; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(program.to_dict(), indent=2) + "\n")
    return path


def program_from_dict(data, path: str = "") -> Program:
    """Check and convert a decoded program file (see the module docstring)."""
    where = path or "program"
    if not isinstance(data, dict):
        raise ProgramFileError(f"{where}: the top level must be a JSON object, got {type(data).__name__}", path, "")
    if data.get("format") != FORMAT:
        raise ProgramFileError(f"{where}: 'format' must be {FORMAT!r}, got {data.get('format')!r}", path, "format")
    version = data.get("version")
    if version != VERSION:
        raise ProgramFileError(
            f"{where}: unsupported version {version!r}; this safecobot reads version {VERSION}", path, "version"
        )
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        raise ProgramFileError(f"{where}: 'robot' must be an object with 'name' and 'n'", path, "robot")
    n = robot.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ProgramFileError(f"{where}: robot.n must be a positive integer, got {n!r}", path, "robot.n")
    name = robot.get("name", "")
    if not isinstance(name, str):
        raise ProgramFileError(f"{where}: robot.name must be a string, got {name!r}", path, "robot.name")
    steps_in = data.get("steps")
    if not isinstance(steps_in, list):
        raise ProgramFileError(f"{where}: 'steps' must be a list, got {steps_in!r}", path, "steps")
    steps: list[MoveStep | GripperStep] = []
    for i, s in enumerate(steps_in):
        at = f"steps[{i}]"
        if not isinstance(s, dict):
            raise ProgramFileError(f"{where}: {at} must be an object, got {s!r}", path, at)
        kind = s.get("kind")
        try:
            if kind == "move":
                for key in ("position", "quaternion_wxyz", "q"):
                    if key not in s:
                        raise ProgramFileError(f"{at} has no {key!r}", path, f"{at}.{key}")
                pos = _vector(s["position"], 3, f"{at}.position", path)
                quat = _vector(s["quaternion_wxyz"], 4, f"{at}.quaternion_wxyz", path)
                q = _vector(s["q"], n, f"{at}.q", path)
                steps.append(MoveStep(pos, quat, q, s.get("name", "")))
            elif kind == "gripper":
                if "open" not in s:
                    raise ProgramFileError(f"{at} has no 'open'", path, f"{at}.open")
                steps.append(GripperStep(s["open"], s.get("output", 0)))
            else:
                raise ProgramFileError(f"{at}.kind must be 'move' or 'gripper', got {kind!r}", path, f"{at}.kind")
        except ProgramFileError as exc:
            field_ = exc.where if exc.where.startswith(at) else f"{at}.{exc.where}" if exc.where else at
            msg = str(exc)
            if not msg.startswith(where):
                msg = f"{where}: {msg if msg.startswith(at) else at + ': ' + msg}"
            raise ProgramFileError(msg, path, field_) from None
    return Program(tuple(steps), name, n)


def load_program(path) -> Program:
    """Read a program file written by :func:`save_program`; bad files raise ProgramFileError."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ProgramFileError(f"{p}: cannot read the program file ({exc.strerror or exc})", str(p), "") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProgramFileError(
            f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", str(p), ""
        ) from None
    return program_from_dict(data, str(p))


__all__ = [
    "FORMAT",
    "VERSION",
    "MoveStep",
    "GripperStep",
    "Program",
    "save_program",
    "load_program",
    "program_from_dict",
]
