"""Input conversion, strict kernel dispatch and status-to-error mapping for the geometry wrappers."""

from __future__ import annotations

import numpy as np

from .._checks import as_float_array
from ..errors import InputShapeError, NonFiniteError
from ._segment_kernels import COORD_LIMIT, NEGATIVE_RADIUS, NONFINITE, OK, SHAPE


class Frozen:
    """One signature of a Numba dispatcher, compiled on first use and then frozen.

    ``Frozen(kernel, signature)()`` returns the dispatcher after compiling ``signature`` (from
    Numba's cache when present) and disabling further compilation. A frozen dispatcher still
    type-checks every call in C (about 0.14 µs per array argument) but raises ``TypeError`` for
    anything that does not match instead of compiling a new version, so the wrappers can send
    lists, integer or read-only arrays through their converting slow path.
    """

    __slots__ = ("dispatcher", "ready", "signature")

    def __init__(self, dispatcher, signature) -> None:
        self.dispatcher = dispatcher
        self.signature = tuple(signature)
        self.ready = False

    def __call__(self):
        if not self.ready:
            self.dispatcher.compile(self.signature)
            self.dispatcher.disable_compile()
            self.ready = True
        return self.dispatcher


def _writable_contiguous(x, name: str) -> np.ndarray:
    """float64, C-contiguous and writeable (the kernels' one compiled layout); copies only if needed."""
    arr = np.ascontiguousarray(as_float_array(x, name))
    return arr if arr.flags.writeable else arr.copy()


def points(x, name: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of shape (k, 3); a single (3,) point is not accepted."""
    arr = _writable_contiguous(x, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputShapeError(f"{name} must have shape (k, 3) (one 3-D point per row, in m), got {arr.shape}")
    return arr


def point(x, name: str) -> np.ndarray:
    """``x`` as a float64 array of shape (3,)."""
    arr = _writable_contiguous(x, name)
    if arr.shape != (3,):
        raise InputShapeError(f"{name} must be a 3-D point of shape (3,) in m, got shape {arr.shape}")
    return arr


def radii(x, k: int, name: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of shape (k,)."""
    arr = _writable_contiguous(x, name)
    if arr.shape != (k,):
        raise InputShapeError(f"{name} must have shape ({k},) (one radius in m per capsule), got {arr.shape}")
    return arr


def raise_for_status(status: int, named: dict[str, np.ndarray]) -> None:
    """Raise the typed error that a kernel's non-zero status stands for, naming the culprit."""
    if status == OK:
        return
    if status == SHAPE:
        shapes = ", ".join(f"{k} {np.shape(v)}" for k, v in named.items())
        raise InputShapeError(f"inconsistent or empty shapes: {shapes}")
    if status == NEGATIVE_RADIUS:
        for name, arr in named.items():
            if name.startswith("r") and np.any(np.asarray(arr) < 0):
                raise InputShapeError(f"{name} must be >= 0 (capsule radii in m), got {np.asarray(arr).tolist()}")
        raise InputShapeError("capsule radii must be >= 0")
    if status == NONFINITE:
        for name, arr in named.items():
            a = np.asarray(arr)
            if not np.isfinite(a).all():
                raise NonFiniteError(f"{name} holds NaN or infinity")
        for name, arr in named.items():
            if np.any(np.abs(np.asarray(arr)) > COORD_LIMIT):
                raise NonFiniteError(
                    f"{name} holds values beyond ±{COORD_LIMIT:g} m; the distance kernels accept no larger "
                    "coordinates so that no intermediate overflows"
                )
    raise NonFiniteError(f"geometry kernel failed with status {status}")  # pragma: no cover
