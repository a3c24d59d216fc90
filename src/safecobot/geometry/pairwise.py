"""Every capsule of set A against every capsule of set B: the collision-avoidance query.

Typical use: A = the robot's capsules from ``safecobot.kinematics.capsule_endpoints(model, q)``,
B = the coworker's capsules from the perception layer, both in the robot base frame; the
controller reads the minimum distance, its closest points and the normal every control cycle.
"""

from __future__ import annotations

import numpy as np
from numba import types

from .._checks import as_float_array
from .._fastcall import FastKernel
from ..errors import InputShapeError, InputTypeError
from . import _capsule_kernels as K
from ._calls import Frozen, points, radii, raise_for_status

_MAT = types.Array(types.float64, 2, "A")
_VEC = types.Array(types.float64, 1, "A")
_BUF = types.Array(types.float64, 1, "C")
_FROZEN = Frozen(K.pairwise_kernel, (_MAT, _MAT, _VEC, _MAT, _MAT, _VEC, _BUF))
_KERNEL = None  # the frozen dispatcher once compiled; None makes the fast path fall through
_FROZEN_PACKED = Frozen(K.pairwise_packed_kernel, (_MAT, _MAT, _BUF))
_KERNEL_PACKED = None
# PairwiseQuery owns both of its buffers (C-contiguous float64), so it may skip the type check.
_QUERY = FastKernel(K.pairwise_query_kernel, _BUF, slot=(globals(), "_QUERY"))


class PairwiseResult:
    """Distances of every capsule of A against every capsule of B, and the closest pair.

    Create one with ``PairwiseResult(kA, kB)`` and pass it as ``out=`` to :func:`pairwise` on a
    hot path: each call overwrites its arrays in place (copy what must outlive the next call).

    Attributes
    ----------
    distances : ndarray, shape (kA, kB)
        Signed distance of capsule A[i] and capsule B[j] [m], negative when they overlap.
    point_a, point_b : ndarray, shape (3,)
        Closest points on the axes of the closest pair [m] (surface points:
        ``point_a + RA[i] * normal`` and ``point_b - RB[j] * normal``).
    normal : ndarray, shape (3,)
        Unit vector from A[i] towards B[j] (rules for touching axes as in
        :class:`~safecobot.geometry.CapsuleDistance`).
    index : tuple of int
        (i, j) of the closest pair; the first in row-major order on exact ties.
    distance : float
        Its signed distance [m], equal to ``distances[index]``.
    """

    __slots__ = ("_buf", "_m", "distances", "normal", "point_a", "point_b", "shape")

    def __init__(self, ka: int, kb: int, _buffer: np.ndarray | None = None) -> None:
        ka, kb = int(ka), int(kb)
        if ka < 1 or kb < 1:
            raise InputShapeError(f"both capsule sets need at least one capsule, got kA={ka}, kB={kb}")
        m = ka * kb
        # _buffer: a zeroed float64 view of the right length owned by a PairwiseQuery
        self._buf = np.zeros(K.buffer_length.py_func(ka, kb)) if _buffer is None else _buffer
        self._buf[m + K.M_KA] = ka
        self._buf[m + K.M_KB] = kb
        self._m = m
        self.shape = (ka, kb)
        self.distances = self._buf[:m].reshape(ka, kb)
        self.point_a = self._buf[m + K.M_PA : m + K.M_PA + 3]
        self.point_b = self._buf[m + K.M_PB : m + K.M_PB + 3]
        self.normal = self._buf[m + K.M_N : m + K.M_N + 3]

    @property
    def index(self) -> tuple[int, int]:
        return int(self._buf[self._m + K.M_I]), int(self._buf[self._m + K.M_J])

    @property
    def distance(self) -> float:
        return float(self._buf[self._m + K.M_DIST])

    def __repr__(self) -> str:
        return f"PairwiseResult(shape={self.shape}, index={self.index}, distance={self.distance:.6g})"


def pairwise(PA, UA, RA, PB, UB, RB, *, out: PairwiseResult | None = None) -> PairwiseResult:
    """Signed distance of every capsule of A to every capsule of B, and the closest pair's geometry.

    The (kA, kB) matrix comes from the QR method (Alg. 3.1, branch-free, per-capsule work of set
    B hoisted); the closest pair is then recomputed from its closest points, so
    ``distance``, ``point_a``, ``point_b`` and ``normal`` carry no cancellation error.

    Parameters
    ----------
    PA, UA : array_like, shape (kA, 3)
        Axis start and end points of the capsules of A [m], e.g. the robot in its base frame.
    RA : array_like, shape (kA,)
        Their radii [m], >= 0.
    PB, UB : array_like, shape (kB, 3)
        Axes of the capsules of B [m], same frame, e.g. the human.
    RB : array_like, shape (kB,)
        Their radii [m], >= 0.
    out : PairwiseResult, optional
        Result of a previous call with the same (kA, kB), filled in place. With ``out`` and
        float64 ndarrays a 7 x 10 call costs about 2 µs (see docs/benchmarks.md).

    Returns
    -------
    PairwiseResult
        ``out`` if given, else a new one.

    Raises
    ------
    InputShapeError
        Shapes are not (k, 3) / (k,), are inconsistent, a set is empty, ``out`` has another
        shape, or a radius is negative.
    InputTypeError
        ``out`` is not a :class:`PairwiseResult`, or an input is not numeric.
    NonFiniteError
        An input holds NaN or infinity, or a value beyond ±1e50 m.
    """
    if out is not None:
        try:  # fast path: float64 ndarrays of the right dimensions, checked in C by Numba
            status = _KERNEL(PA, UA, RA, PB, UB, RB, out._buf)
        except (TypeError, AttributeError):
            status = -1
        if status == 0:
            return out
    return _pairwise_checked(PA, UA, RA, PB, UB, RB, out)


def _pairwise_checked(PA, UA, RA, PB, UB, RB, out):
    """Convert and validate every argument, then run the kernel (first call, odd inputs, errors)."""
    global _KERNEL
    PA, UA, PB, UB = points(PA, "PA"), points(UA, "UA"), points(PB, "PB"), points(UB, "UB")
    RA, RB = radii(RA, PA.shape[0], "RA"), radii(RB, PB.shape[0], "RB")
    named = {"PA": PA, "UA": UA, "RA": RA, "PB": PB, "UB": UB, "RB": RB}
    if UA.shape != PA.shape or UB.shape != PB.shape:
        raise_for_status(K.SHAPE, named)
    if out is None:
        out = PairwiseResult(PA.shape[0], PB.shape[0])
    elif not isinstance(out, PairwiseResult):
        raise InputTypeError(f"out must be a PairwiseResult, got {type(out).__name__}")
    elif out.shape != (PA.shape[0], PB.shape[0]):
        raise_for_status(K.SHAPE, {**named, "out": np.empty(out.shape)})
    _KERNEL = _FROZEN()
    raise_for_status(_KERNEL(PA, UA, RA, PB, UB, RB, out._buf), named)
    return out


def pack_capsules(P, U, R) -> np.ndarray:
    """Capsule table (k, 7) ``[start (3), end (3), radius]`` [m] for :func:`pairwise_packed`.

    ``safecobot.kinematics.capsule_table(model, q)`` produces the robot's table directly.
    """
    P, U = points(P, "P"), points(U, "U")
    R = radii(R, P.shape[0], "R")
    if U.shape != P.shape:
        raise InputShapeError(f"P and U must have the same shape, got {P.shape} and {U.shape}")
    return np.ascontiguousarray(np.column_stack([P, U, R]))


def pairwise_packed(A, B, *, out: PairwiseResult | None = None) -> PairwiseResult:
    """:func:`pairwise` on capsule tables A (kA, 7) and B (kB, 7), columns start (3), end (3), radius.

    The same computation with three arguments instead of seven, which is what makes the control-loop
    call fast (a 7 x 10 query with ``out=`` costs under 2 µs from Python, see docs/benchmarks.md).
    Inputs other than float64 (k, 7) ndarrays, and all errors, go through :func:`pairwise`'s checks.
    """
    if out is not None:
        try:
            status = _KERNEL_PACKED(A, B, out._buf)
        except (TypeError, AttributeError):
            status = -1
        if status == 0:
            return out
    return _pairwise_packed_checked(A, B, out)


def _pairwise_packed_checked(A, B, out):
    global _KERNEL_PACKED
    tables = []
    for name, T in (("A", A), ("B", B)):
        T = np.ascontiguousarray(as_float_array(T, name))
        if T.ndim != 2 or T.shape[1] != 7:
            raise InputShapeError(
                f"{name} must be a capsule table of shape (k, 7): start (3), end (3), radius; got {T.shape}"
            )
        tables.append(T)
    A, B = tables
    result = _pairwise_checked(A[:, 0:3], A[:, 3:6], A[:, 6], B[:, 0:3], B[:, 3:6], B[:, 6], out)
    _KERNEL_PACKED = _FROZEN_PACKED()
    return result


class PairwiseQuery:
    """A preallocated robot-vs-human query for control loops: write the tables, then :meth:`run`.

    Parameters
    ----------
    ka, kb : int
        Number of capsules in sets A and B.

    Attributes
    ----------
    a, b : ndarray, shape (ka, 7) and (kb, 7)
        Writable capsule tables, columns start (3), end (3), radius [m]; fill them in place each
        cycle (``safecobot.kinematics.capsule_table(model, q, out=query.a)``).
    result : PairwiseResult
        Overwritten by every :meth:`run`.

    Inputs and outputs live in buffers this object owns, so :meth:`run` passes two arrays of a known
    layout straight to the compiled kernel: a 7 x 10 query costs under 2 µs from Python.
    """

    __slots__ = ("_block", "a", "b", "result")

    def __init__(self, ka: int, kb: int) -> None:
        ka, kb = int(ka), int(kb)
        if ka < 1 or kb < 1:
            raise InputShapeError(f"both capsule sets need at least one capsule, got kA={ka}, kB={kb}")
        # one block: (ka, kb), the two tables, then the result buffer -- a single kernel argument
        n_in = 2 + 7 * (ka + kb)
        self._block = np.zeros(n_in + K.buffer_length.py_func(ka, kb))
        self._block[0], self._block[1] = ka, kb
        self.a = self._block[2 : 2 + 7 * ka].reshape(ka, 7)
        self.b = self._block[2 + 7 * ka : n_in].reshape(kb, 7)
        self.result = PairwiseResult(ka, kb, _buffer=self._block[n_in:])

    def run(self) -> PairwiseResult:
        """Distances of every capsule of ``a`` to every capsule of ``b``; raises like :func:`pairwise`."""
        if _QUERY(self._block) != 0:
            # the kernel found bad input: the checked path names it and raises
            pairwise_packed(self.a.copy(), self.b.copy(), out=PairwiseResult(*self.result.shape))
        return self.result
