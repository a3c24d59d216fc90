"""How public functions call their Numba kernels, and what a kernel's status code means.

This is the one calling convention of the package (docs/design-notes.md, "Calling kernels"):

* **Kernels** are ``@njit(cache=True)`` functions on plain float64 arrays in private
  ``_kernels.py`` modules. They check lengths and finiteness themselves and return a
  :class:`Status` (an ``int``; 0 = ok) instead of raising, so the hot path of a wrapper does no
  Python-side validation beyond what the kernel's memory layout needs.
* **Wrappers** (the typed public functions) call a kernel through one :class:`Kernel`, the
  compiled entry point of one explicit signature: a Numba dispatcher spends ~0.15 µs per array
  argument resolving types, an entry point none. The wrapper guarantees the layout the signature
  states (float64 ndarray of the right ndim; outputs C-contiguous); anything else is converted
  first (:mod:`safecobot._checks`). Only the layout matters to an entry point, so this is safe.
* **Errors**: a non-zero status goes to :func:`raise_for_status`, the one mapping from status
  codes to the typed errors of :mod:`safecobot.errors`; it inspects the arguments to name the one
  that was wrong.

Numba folds module-level integers into compiled code, and its cache is keyed on the kernel's own
file only: the status values below are therefore fixed for good (append new ones, never renumber).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from enum import IntEnum
from typing import Any

import numpy as np
from numba import types

from .errors import (
    ConvergenceError,
    InfeasiblePathError,
    InputShapeError,
    InputValueError,
    NonFiniteError,
    SafecobotError,
    SingularityError,
)


class Status(IntEnum):
    """Return codes of every kernel (0 = ok). The values are part of the compiled kernels: never renumber."""

    OK = 0
    NONFINITE = 1  #: an input holds NaN or infinity (or a value beyond the kernel's coordinate limit)
    SINGULAR = 2  #: a matrix that must be inverted is numerically singular
    SHAPE = 3  #: array lengths disagree with the model or with each other, or a set is empty
    NEGATIVE = 4  #: a value that must be >= 0 (a radius, a range, a length) is negative
    CAPACITY = 5  #: more items than a preallocated table holds
    NONFINITE_RESULT = 6  #: finite inputs produced a non-finite result (overflow)
    NOT_CONVERGED = 7  #: an iteration did not reach its tolerance within its budget
    EMPTY_SET = 8  #: a feasible set became empty (time-optimal path parametrisation)
    START_UNREACHABLE = 9  #: the start state lies outside the feasible set
    GEOM_TYPE = 10  #: a geometry type the kernel cannot handle
    HELD_SPEED = 11  #: outcome, not an error: a step was held because it would still be too fast
    HELD_LIMIT = 12  #: outcome, not an error: a step was held because it would leave the joint limits


#: Codes that report how a step ended rather than an error (no exception belongs to them).
OUTCOMES = frozenset({Status.OK, Status.HELD_SPEED, Status.HELD_LIMIT})


# Plain ints for the kernels (Numba compiles these module globals in as constants).
OK = int(Status.OK)
NONFINITE = int(Status.NONFINITE)
SINGULAR = int(Status.SINGULAR)
SHAPE = int(Status.SHAPE)
NEGATIVE = int(Status.NEGATIVE)
CAPACITY = int(Status.CAPACITY)
NONFINITE_RESULT = int(Status.NONFINITE_RESULT)
NOT_CONVERGED = int(Status.NOT_CONVERGED)
EMPTY_SET = int(Status.EMPTY_SET)
START_UNREACHABLE = int(Status.START_UNREACHABLE)
GEOM_TYPE = int(Status.GEOM_TYPE)
HELD_SPEED = int(Status.HELD_SPEED)
HELD_LIMIT = int(Status.HELD_LIMIT)

#: The typed error each status stands for: the one mapping of the package.
ERROR_OF_STATUS: dict[Status, type[SafecobotError]] = {
    Status.NONFINITE: NonFiniteError,
    Status.SINGULAR: SingularityError,
    Status.SHAPE: InputShapeError,
    Status.NEGATIVE: InputValueError,
    Status.CAPACITY: InputShapeError,
    Status.NONFINITE_RESULT: NonFiniteError,
    Status.NOT_CONVERGED: ConvergenceError,
    Status.EMPTY_SET: InfeasiblePathError,
    Status.START_UNREACHABLE: InfeasiblePathError,
    Status.GEOM_TYPE: InputValueError,
}

# ---------------------------------------------------------------------- argument layouts of signatures
PACKED = types.Array(types.float64, 2, "C", readonly=True)  #: RobotModel.packed, tcp_offset
CONST_VEC = types.Array(types.float64, 1, "C", readonly=True)  #: RobotModel.gravity and other constants
VEC = types.Array(types.float64, 1, "A")  #: joint vectors and points: any stride
MAT = types.Array(types.float64, 2, "A")  #: (k, 3) point sets and other inputs: any stride
OUT1 = types.Array(types.float64, 1, "C")  #: outputs and work buffers
OUT2 = types.Array(types.float64, 2, "C")
OUT3 = types.Array(types.float64, 3, "C")
INT_OUT1 = types.Array(types.int64, 1, "C")  #: integer outputs and work buffers (indices, labels)
INT = types.int64
FLOAT = types.float64
BOOL = types.boolean


class Kernel:
    """An ``@njit`` kernel called through the entry point of one explicit signature.

    ``Kernel(dispatcher, *signature).entry(*args)`` runs the compiled code: the first call
    compiles ``signature`` (or loads it from Numba's cache) and replaces ``entry`` by the bare
    entry point, so every later call is one attribute lookup plus the C call.

    Callers must pass arguments whose memory layout matches ``signature`` (dtype, ndim,
    contiguity); the public wrappers guarantee it. The kernel's own ``py_func`` and dispatcher
    stay available for tests (``kernel.dispatcher``).
    """

    __slots__ = ("dispatcher", "entry", "signature")

    def __init__(self, dispatcher: Any, *signature: Any) -> None:
        self.dispatcher = dispatcher
        self.signature = tuple(signature)
        self.entry: Callable[..., Any] = self._first_call

    def compile(self) -> Callable[..., Any]:
        """Compile (or load from the cache) the signature and install its entry point as ``entry``."""
        self.dispatcher.compile(self.signature)
        self.entry = self.dispatcher.overloads[self.signature].entry_point
        return self.entry

    def _first_call(self, *args: Any) -> Any:
        return self.compile()(*args)

    def __repr__(self) -> str:
        state = "compiled" if self.entry != self._first_call else "not compiled yet"
        return f"Kernel({getattr(self.dispatcher, '__name__', self.dispatcher)!r}, {state})"


# ---------------------------------------------------------------------- status -> typed error
ShapeSpec = tuple[int | None, ...] | tuple[tuple[int | None, ...], str]


def _shape_text(shape: tuple[int | None, ...]) -> str:
    inner = ", ".join("any" if s is None else str(s) for s in shape)
    return f"({inner},)" if len(shape) == 1 else f"({inner})"


def _shape_mismatch(args: Mapping[str, Any], shapes: Mapping[str, ShapeSpec]) -> str | None:
    for name, spec in shapes.items():
        if name not in args:
            continue
        hint = ""
        if len(spec) == 2 and isinstance(spec[1], str):
            want, hint = spec[0], spec[1]
        else:
            want = spec
        got = np.shape(args[name])
        if len(got) != len(want) or any(w is not None and w != g for w, g in zip(want, got)):
            return f"{name} must have shape {_shape_text(want)}{' ' + hint if hint else ''}, got {got}"
    return None


def _first_nonfinite(args: Mapping[str, Any]) -> str | None:
    for name, arr in args.items():
        a = np.asarray(arr, dtype=float)
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a.ravel()))
            return f"{name} holds NaN or infinity at flat indices {bad[:10].tolist()}"
    return None


def error_for_status(
    status: int,
    args: Mapping[str, Any] | None = None,
    *,
    shapes: Mapping[str, ShapeSpec] | None = None,
    nonnegative: tuple[str, ...] | None = None,
    coord_limit: float | None = None,
    detail: str = "",
    cls: type[SafecobotError] | None = None,
) -> SafecobotError:
    """The typed error that a kernel's non-zero ``status`` stands for, with a message naming the culprit.

    Parameters
    ----------
    status : int
        A :class:`Status` value other than OK.
    args : mapping of str to array_like, optional
        The kernel's inputs by the names the caller knows them (e.g. ``{"q": q, "qd": qd}``),
        inspected to say which one was wrong.
    shapes : mapping of str to shape, optional
        Expected shapes (``None`` = any size), optionally with a hint: ``{"q": ((7,), "for this
        7-joint model")}``. Used for :attr:`Status.SHAPE` to name the first mismatch.
    nonnegative : tuple of str, optional
        Arguments that must be >= 0 (default: every argument), for :attr:`Status.NEGATIVE`.
    coord_limit : float, optional
        For :attr:`Status.NONFINITE`: the largest magnitude the kernel accepts (values beyond it
        count as non-finite, so that no intermediate overflows).
    detail : str
        Replaces the generic message when the arguments do not explain the status (e.g. "the mass
        matrix is not numerically positive definite at this configuration").
    cls : type, optional
        A subclass of the status' own class, for a domain's more specific error (a negative laser
        range is a :class:`~safecobot.errors.ScanValueError`, an :class:`InputValueError`).
    """
    code = Status(status)
    if code in OUTCOMES:
        raise ValueError(f"Status.{code.name} is an outcome, not an error")
    mapped = ERROR_OF_STATUS[code]
    if cls is None:
        cls = mapped
    elif not issubclass(cls, mapped):
        raise TypeError(f"{cls.__name__} is not a {mapped.__name__}, the error of Status.{code.name}")
    args = {} if args is None else args
    message: str | None = None
    if code is Status.SHAPE and shapes:
        message = _shape_mismatch(args, shapes)
    elif code is Status.NONFINITE:
        message = _first_nonfinite(args)
        if message is None and coord_limit is not None:
            for name, arr in args.items():
                if np.any(np.abs(np.asarray(arr, dtype=float)) > coord_limit):
                    message = (
                        f"{name} holds values beyond ±{coord_limit:g}; the kernel accepts no larger "
                        "magnitudes so that no intermediate overflows"
                    )
                    break
        if message is None and not detail:
            message = "the computation produced non-finite values from finite input (overflow)"
    elif code is Status.NEGATIVE:
        for name in nonnegative if nonnegative is not None else tuple(args):
            if name in args and np.any(np.asarray(args[name], dtype=float) < 0):
                a = np.asarray(args[name], dtype=float)
                message = f"{name} must be >= 0, got {a.ravel()[:10].tolist()}"
                break
    elif code is Status.NONFINITE_RESULT and not detail:
        message = "the computation produced non-finite values from finite input (overflow)"
    if message is None:
        if detail:
            message = detail
        elif code is Status.SHAPE:
            listed = ", ".join(f"{k} {np.shape(v)}" for k, v in args.items())
            message = f"inconsistent or empty shapes: {listed}" if listed else "inconsistent or empty shapes"
        else:
            message = f"kernel reported {code.name.lower().replace('_', ' ')}"
    return cls(message)


def raise_for_status(
    status: int,
    args: Mapping[str, Any] | None = None,
    *,
    shapes: Mapping[str, ShapeSpec] | None = None,
    nonnegative: tuple[str, ...] | None = None,
    coord_limit: float | None = None,
    detail: str = "",
    cls: type[SafecobotError] | None = None,
) -> None:
    """Raise :func:`error_for_status` for an error ``status``; return for OK and the other :data:`OUTCOMES`."""
    if status and status not in OUTCOMES:
        raise error_for_status(
            status, args, shapes=shapes, nonnegative=nonnegative, coord_limit=coord_limit, detail=detail, cls=cls
        )


def joint_shapes(n: int, *names: str) -> dict[str, ShapeSpec]:
    """Shape specs ``{name: ((n,), "for this n-joint model")}`` for :func:`raise_for_status`."""
    return dict.fromkeys(names, ((n,), f"for this {n}-joint model"))


__all__ = [
    "BOOL",
    "CONST_VEC",
    "ERROR_OF_STATUS",
    "OUTCOMES",
    "FLOAT",
    "INT",
    "INT_OUT1",
    "MAT",
    "OUT1",
    "OUT2",
    "OUT3",
    "PACKED",
    "VEC",
    "Kernel",
    "Status",
    "error_for_status",
    "joint_shapes",
    "raise_for_status",
]
