"""Exception hierarchy of safecobot.

Every error raised for bad input derives from :class:`SafecobotError` and from the
matching built-in (``ValueError`` or ``TypeError``), so callers can catch either.
Messages say what was wrong and what is allowed.
"""

from __future__ import annotations


class SafecobotError(Exception):
    """Base class of every error safecobot raises on purpose."""


class InputShapeError(SafecobotError, ValueError):
    """An array argument has the wrong shape or number of dimensions."""


class InputTypeError(SafecobotError, TypeError):
    """An argument has a type that cannot be interpreted (e.g. a string where numbers are needed)."""


class NonFiniteError(SafecobotError, ValueError):
    """An input holds NaN or infinity, or a computation would produce them."""


class ModelError(SafecobotError, ValueError):
    """Robot model data are invalid (non-positive mass, bad limits, bad link number, ...)."""


class InertiaError(ModelError):
    """An inertia tensor is not symmetric, not positive definite or violates the triangle inequality."""


class JointLimitError(SafecobotError, ValueError):
    """A joint position, velocity or torque lies outside the model's limits."""


class SingularityError(SafecobotError, ValueError):
    """A matrix that must be inverted is (numerically) singular."""


class ConvergenceError(SafecobotError, RuntimeError):
    """An iterative solver did not reach its tolerance.

    Attributes
    ----------
    result : object
        The solver's last result (e.g. an :class:`~safecobot.kinematics.IKResult`), for diagnosis.
    """

    def __init__(self, message: str, result: object = None) -> None:
        super().__init__(message)
        self.result = result


class UnreachablePoseError(ConvergenceError):
    """Inverse kinematics found no joint configuration within limits that reaches the target pose."""


__all__ = [
    "SafecobotError",
    "InputShapeError",
    "InputTypeError",
    "NonFiniteError",
    "ModelError",
    "InertiaError",
    "JointLimitError",
    "SingularityError",
    "ConvergenceError",
    "UnreachablePoseError",
]
