"""Input conversion for the geometry wrappers' checked path (inputs that are not float64 arrays already)."""

from __future__ import annotations

import numpy as np

from .._checks import as_float_array
from ..errors import InputShapeError


def _writable_contiguous(x, name: str) -> np.ndarray:
    """float64, C-contiguous and writeable; copies only if needed."""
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
