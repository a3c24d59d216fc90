"""Every capsule of set A against every capsule of set B: the collision-avoidance query.

Typical use: A = the robot's capsules from ``safecobot.kinematics.capsule_endpoints(model, q)``,
B = the coworker's capsules from the perception layer, both in the robot base frame; the
controller reads the minimum distance, its closest points and the normal every control cycle.

Calls of float64 arrays of the right dimensions go straight to the compiled kernel, which checks
shapes, finiteness and radii itself; anything else (lists, other dtypes, errors) takes the checked
path, which converts the inputs and names the argument that is wrong.
"""

from __future__ import annotations

import numpy as np

from .._checks import F64, as_float_array
from .._kernel_call import MAT, OUT1, SHAPE, VEC, Kernel, raise_for_status
from ..errors import InputShapeError, InputTypeError
from . import _capsule_kernels as K
from ._inputs import points, radii
from ._segment_kernels import COORD_LIMIT, TABLE_ROWS

_PAIRWISE = Kernel(K.pairwise_kernel, MAT, MAT, VEC, MAT, MAT, VEC, OUT1)
_PACKED = Kernel(K.pairwise_packed_kernel, MAT, MAT, OUT1)
# plain calls: a new, unfilled buffer whose sizes the kernel writes
_PAIRWISE_NEW = Kernel(K.pairwise_new_kernel, MAT, MAT, VEC, MAT, MAT, VEC, OUT1)
_PACKED_NEW = Kernel(K.pairwise_packed_new_kernel, MAT, MAT, OUT1)
# PairwiseQuery owns its one buffer (C-contiguous float64): a single argument
_QUERY = Kernel(K.pairwise_query_kernel, OUT1)

_RADII = ("RA", "RB")
# K.buffer_length(kA, kB) = kA kB + META_LEN + (TABLE_ROWS + 1) kB + ROW_ROWS kA, written out on the hot path
_PER_A, _PER_B, _META = K.ROW_ROWS, TABLE_ROWS + 1, K.META_LEN
_buffer_length = K.buffer_length.py_func
_new = object.__new__
_empty = np.empty


class PairwiseResult:
    """Distances of every capsule of A against every capsule of B, and the closest pair.

    Create one with ``PairwiseResult(kA, kB)`` and pass it as ``out=`` to :func:`pairwise` on a
    hot path: each call overwrites its arrays in place (copy what must outlive the next call).
    Everything lives in one float64 buffer; the array attributes are views of it, made on first
    access and then kept, so a result costs one allocation.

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
    shape : tuple of int
        (kA, kB).
    """

    __slots__ = ("_buf", "_distances", "_m", "_normal", "_point_a", "_point_b", "shape")

    _buf: np.ndarray
    _m: int
    shape: tuple[int, int]
    _distances: np.ndarray
    _point_a: np.ndarray
    _point_b: np.ndarray
    _normal: np.ndarray

    def __init__(self, ka: int, kb: int, _buffer: np.ndarray | None = None) -> None:
        ka, kb = int(ka), int(kb)
        if ka < 1 or kb < 1:
            raise InputShapeError(f"both capsule sets need at least one capsule, got kA={ka}, kB={kb}")
        m = ka * kb
        # _buffer: a zeroed float64 view of the right length owned by a PairwiseQuery
        self._buf = np.zeros(_buffer_length(ka, kb)) if _buffer is None else _buffer
        self._buf[m + K.M_KA] = ka
        self._buf[m + K.M_KB] = kb
        self._m = m
        self.shape = (ka, kb)

    def _view(self, start: int, stop: int) -> np.ndarray:
        return self._buf[self._m + start : self._m + stop]

    @property
    def distances(self) -> np.ndarray:
        try:
            return self._distances
        except AttributeError:
            self._distances = self._buf[: self._m].reshape(self.shape)
            return self._distances

    @property
    def point_a(self) -> np.ndarray:
        try:
            return self._point_a
        except AttributeError:
            self._point_a = self._view(K.M_PA, K.M_PA + 3)
            return self._point_a

    @property
    def point_b(self) -> np.ndarray:
        try:
            return self._point_b
        except AttributeError:
            self._point_b = self._view(K.M_PB, K.M_PB + 3)
            return self._point_b

    @property
    def normal(self) -> np.ndarray:
        try:
            return self._normal
        except AttributeError:
            self._normal = self._view(K.M_N, K.M_N + 3)
            return self._normal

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
        Result of a previous call with the same (kA, kB), filled in place. With float64 ndarrays a
        7 x 10 call costs about 1.9 µs with ``out`` and 2.6 µs without (see docs/benchmarks.md).

    Returns
    -------
    PairwiseResult
        ``out`` if given, else a new one.

    Raises
    ------
    InputShapeError
        Shapes are not (k, 3) / (k,), are inconsistent, a set is empty, or ``out`` has another shape.
    InputValueError
        A radius is negative.
    InputTypeError
        ``out`` is not a :class:`PairwiseResult`, or an input is not numeric.
    NonFiniteError
        An input holds NaN or infinity, or a value beyond ±1e50 m.
    """
    # float64 arrays of the right ndim go straight to the kernel, which checks everything else
    # (AttributeError: not arrays; TypeError: an array-like the entry point cannot unbox)
    if out is None:
        try:
            if (
                PA.dtype is UA.dtype is RA.dtype is PB.dtype is UB.dtype is RB.dtype is F64
                and PA.ndim == UA.ndim == PB.ndim == UB.ndim == 2
                and RA.ndim == RB.ndim == 1
            ):  # a new result, unfilled: the kernel checks the sizes and writes them
                res = _new(PairwiseResult)
                ka, kb = len(PA), len(PB)
                res._m = m = ka * kb
                res._buf = buf = _empty(m + _META + _PER_B * kb + _PER_A * ka)
                res.shape = (ka, kb)
                if not _PAIRWISE_NEW.entry(PA, UA, RA, PB, UB, RB, buf):
                    return res
        except (AttributeError, TypeError):
            pass
    elif type(out) is PairwiseResult:
        try:
            if (
                PA.dtype is UA.dtype is RA.dtype is PB.dtype is UB.dtype is RB.dtype is F64
                and PA.ndim == UA.ndim == PB.ndim == UB.ndim == 2
                and RA.ndim == RB.ndim == 1
                and not _PAIRWISE.entry(PA, UA, RA, PB, UB, RB, out._buf)
            ):
                return out
        except (AttributeError, TypeError):
            pass
    return _pairwise_checked(PA, UA, RA, PB, UB, RB, out)


def _result_for(out, ka: int, kb: int) -> PairwiseResult:
    """``out`` checked against the set sizes, or a new result (the checked paths)."""
    if out is None:
        return PairwiseResult(ka, kb)
    if not isinstance(out, PairwiseResult):
        raise InputTypeError(f"out must be a PairwiseResult, got {type(out).__name__}")
    if out.shape != (ka, kb):
        raise InputShapeError(f"out was made for {out.shape[0]} x {out.shape[1]} capsules, the inputs have {ka} x {kb}")
    return out


def _pairwise_checked(PA, UA, RA, PB, UB, RB, out) -> PairwiseResult:
    """Convert and validate every argument, then run the kernel (odd inputs and errors)."""
    PA, UA, PB, UB = points(PA, "PA"), points(UA, "UA"), points(PB, "PB"), points(UB, "UB")
    ka, kb = PA.shape[0], PB.shape[0]
    RA, RB = radii(RA, ka, "RA"), radii(RB, kb, "RB")
    named = {"PA": PA, "UA": UA, "RA": RA, "PB": PB, "UB": UB, "RB": RB}
    shapes = {"UA": (ka, 3), "UB": (kb, 3)}
    if UA.shape != PA.shape or UB.shape != PB.shape:
        raise_for_status(SHAPE, named, shapes=shapes)
    out = _result_for(out, ka, kb)
    status = _PAIRWISE.entry(PA, UA, RA, PB, UB, RB, out._buf)
    raise_for_status(status, named, shapes=shapes, nonnegative=_RADII, coord_limit=COORD_LIMIT)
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

    The same computation with three arguments instead of seven (each array argument costs the
    call about 0.1 µs): the form for control loops that keep their capsules as tables
    (``safecobot.kinematics.capsule_table``). Inputs other than float64 (k, 7) ndarrays, and all
    errors, go through the checked path; it raises like :func:`pairwise`.
    """
    if out is None:
        try:
            if A.dtype is B.dtype is F64 and A.ndim == B.ndim == 2:
                res = _new(PairwiseResult)  # a new result, unfilled: the kernel checks the sizes and writes them
                ka, kb = len(A), len(B)
                res._m = m = ka * kb
                res._buf = buf = _empty(m + _META + _PER_B * kb + _PER_A * ka)
                res.shape = (ka, kb)
                if not _PACKED_NEW.entry(A, B, buf):
                    return res
        except (AttributeError, TypeError):
            pass
    elif type(out) is PairwiseResult:
        try:
            if A.dtype is B.dtype is F64 and A.ndim == B.ndim == 2 and not _PACKED.entry(A, B, out._buf):
                return out
        except (AttributeError, TypeError):
            pass
    return _pairwise_packed_checked(A, B, out)


def _pairwise_packed_checked(A, B, out) -> PairwiseResult:
    tables = []
    for name, T in (("A", A), ("B", B)):
        T = np.ascontiguousarray(as_float_array(T, name))
        if T.ndim != 2 or T.shape[1] != 7:
            raise InputShapeError(
                f"{name} must be a capsule table of shape (k, 7): start (3), end (3), radius; got {T.shape}"
            )
        tables.append(T)
    A, B = tables
    out = _result_for(out, A.shape[0], B.shape[0])
    status = _PACKED.entry(A, B, out._buf)
    named = {"A": A, "B": B, "A[:, 6]": A[:, 6], "B[:, 6]": B[:, 6]}
    raise_for_status(status, named, nonnegative=("A[:, 6]", "B[:, 6]"), coord_limit=COORD_LIMIT)
    return out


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

    Inputs and outputs live in one buffer this object owns, so :meth:`run` passes a single array
    of a known layout straight to the compiled kernel: a 7 x 10 query costs about 1.2 µs from Python.
    """

    __slots__ = ("_block", "_run", "a", "b", "result")

    def __init__(self, ka: int, kb: int) -> None:
        ka, kb = int(ka), int(kb)
        if ka < 1 or kb < 1:
            raise InputShapeError(f"both capsule sets need at least one capsule, got kA={ka}, kB={kb}")
        # one block: (ka, kb), the two tables, then the result buffer -- a single kernel argument
        n_in = 2 + 7 * (ka + kb)
        self._block = np.zeros(n_in + _buffer_length(ka, kb))
        self._block[0], self._block[1] = ka, kb
        self.a = self._block[2 : 2 + 7 * ka].reshape(ka, 7)
        self.b = self._block[2 + 7 * ka : n_in].reshape(kb, 7)
        self.result = PairwiseResult(ka, kb, _buffer=self._block[n_in:])
        self._run = _QUERY.compile()  # the kernel's entry point, kept: run() is one slot lookup and the call

    def run(self) -> PairwiseResult:
        """Distances of every capsule of ``a`` to every capsule of ``b``; raises like :func:`pairwise_packed`."""
        if self._run(self._block):
            # the kernel found bad input: the checked path names it and raises
            _pairwise_packed_checked(self.a.copy(), self.b.copy(), PairwiseResult(*self.result.shape))
        return self.result
