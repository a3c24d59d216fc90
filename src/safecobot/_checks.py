"""Input validation shared by every public function.

The hot-path helpers (:func:`joint_vector`, :func:`vec`) cost about 0.1 µs when the input is
already a float64 array of the right kind; lengths and finiteness of hot-path inputs are checked
inside the Numba kernels, which report them with a status code (:mod:`safecobot._kernel_call`).
The fastest wrappers inline the type test themselves,
``type(x) is np.ndarray and x.dtype is F64 and x.ndim == k``, and call these helpers only for
inputs that fail it.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError

#: The float64 dtype object: ``x.dtype is F64`` is the cheapest dtype test.
F64 = np.dtype(np.float64)
_F64 = F64
_STRIDE1 = (8,)


def as_float_array(x, name: str) -> np.ndarray:
    """Return ``x`` as a float64 ndarray, raising :class:`InputTypeError` for non-numeric data."""
    if type(x) is np.ndarray and x.dtype == _F64:
        return x
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name} must be numeric array-like, got {type(x).__name__}: {exc}") from None
    return arr


def joint_vector(x, n: int, name: str = "q") -> np.ndarray:
    """Return ``x`` as a contiguous float64 array of shape (n,); finiteness is checked by the caller.

    The fast path (an already suitable array) costs about 0.1 µs: hot control loops call this.
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.shape == (n,) and x.strides == _STRIDE1:
        return x
    arr = np.ascontiguousarray(as_float_array(x, name))
    if arr.shape != (n,):
        raise InputShapeError(f"{name} must have shape ({n},) for this {n}-joint model, got {arr.shape}")
    return arr


def vec(x, name: str = "q") -> np.ndarray:
    """Any float64 1-D ndarray passes unchanged (~0.1 µs); anything else is converted.

    The kernels check lengths and finiteness themselves and report them through a status code,
    so the hot path does only the type test the kernel's entry point needs.
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.ndim == 1:
        return x
    arr = as_float_array(x, name)
    if arr.ndim != 1:
        raise InputShapeError(f"{name} must be a 1-D array, got shape {arr.shape}")
    return arr


def finite_joint_vector(x, n: int, name: str = "q") -> np.ndarray:
    """Like :func:`joint_vector` and also rejects NaN and infinity."""
    arr = joint_vector(x, n, name)
    if not np.isfinite(arr).all():
        bad = np.flatnonzero(~np.isfinite(arr))
        raise NonFiniteError(f"{name} holds non-finite values at indices {bad.tolist()}: {arr[bad].tolist()}")
    return arr


def finite_array(x, shape: tuple[int | None, ...], name: str) -> np.ndarray:
    """Return a contiguous finite float64 array whose shape matches ``shape`` (None = any size)."""
    arr = np.ascontiguousarray(as_float_array(x, name))
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InputShapeError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise NonFiniteError(f"{name} holds NaN or infinite values")
    return arr


def finite_scalar(value, name: str) -> float:
    """``value`` as a finite float; InputTypeError for strings and non-numbers, NonFiniteError for NaN/inf."""
    if isinstance(value, (str, bytes)):
        raise InputTypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a number, got {type(value).__name__}") from None
    if not math.isfinite(v):
        raise NonFiniteError(f"{name} must be finite, got {v}")
    return v


def check_out(out, shape: tuple[int, ...], name: str = "out") -> np.ndarray:
    """Validate a caller-supplied output buffer: float64, C-contiguous, aligned, writeable, of ``shape``."""
    if not (type(out) is np.ndarray and out.dtype is _F64 and out.shape == shape) or not out.flags.carray:
        got = f"{getattr(out, 'shape', None)} {getattr(out, 'dtype', type(out).__name__)}"
        raise InputShapeError(f"{name} must be a writeable C-contiguous float64 array of shape {shape}, got {got}")
    return out


def pose_matrix(T, name: str = "pose") -> np.ndarray:
    """Validate a 4x4 homogeneous transform (finite, orthonormal rotation, last row 0 0 0 1).

    Raises InputShapeError (not 4x4), NonFiniteError, or InputValueError (a rotation block that is
    not orthonormal with det +1, or another last row).
    """
    T = finite_array(T, (4, 4), name)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise InputValueError(f"{name} rotation block must be orthonormal with det +1")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-12):
        raise InputValueError(f"{name} last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    return T


__all__ = [
    "F64",
    "as_float_array",
    "check_out",
    "finite_array",
    "finite_joint_vector",
    "finite_scalar",
    "joint_vector",
    "pose_matrix",
    "vec",
]
