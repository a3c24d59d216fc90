"""Input checks of the laser pipeline.

Shapes, types and NaN are reported with the package's :mod:`safecobot.errors`; values that are
numbers but cannot be a scan (a negative range, beam angles that do not increase, a scan older
than the previous one) raise :class:`~safecobot.errors.ScanValueError`, an
:class:`~safecobot.errors.InputValueError`. The per-scan range check runs inside the kernel (a
status code), so the hot path here is only a type and shape test.
"""

from __future__ import annotations

import math

import numpy as np

from ..._checks import as_float_array
from ..._kernel_call import NEGATIVE, VEC, Kernel, error_for_status
from ...errors import InputShapeError, InputTypeError, NonFiniteError, ScanValueError
from . import _kernels as K

#: Layout of the kernels' int64 index arrays (labels, first and last beams, partners).
_CHECK_RANGES = Kernel(K.check_ranges, VEC)  # ranges (n,) -> (status, first bad beam)

_F64 = np.dtype(np.float64)


def beam_angles(angles) -> np.ndarray:
    """``angles`` as a read-only C-contiguous float64 (n,) array, checked.

    Raises
    ------
    InputTypeError, InputShapeError, NonFiniteError
        Not numeric, not 1-D with at least 3 beams, NaN or infinite.
    ScanValueError
        Not strictly increasing (counter-clockwise) or spanning more than a full turn.
    """
    a = np.array(as_float_array(angles, "angles_rad"), dtype=float, copy=True, order="C")
    if a.ndim != 1 or a.shape[0] < 3:
        raise InputShapeError(f"angles_rad must be a 1-D array of at least 3 beam angles [rad], got shape {a.shape}")
    if not np.isfinite(a).all():
        bad = np.flatnonzero(~np.isfinite(a))
        raise NonFiniteError(f"angles_rad holds NaN or infinite values at beams {bad[:10].tolist()}")
    step = np.diff(a)
    if not (step > 0.0).all():
        i = int(np.flatnonzero(step <= 0.0)[0])
        raise ScanValueError(
            f"angles_rad must increase strictly (counter-clockwise, scanner frame); "
            f"beam {i + 1} ({a[i + 1]:.6g} rad) does not exceed beam {i} ({a[i]:.6g} rad)"
        )
    if a[-1] - a[0] >= 2.0 * math.pi:
        raise ScanValueError(f"angles_rad spans {a[-1] - a[0]:.6g} rad, more than a full turn")
    a.setflags(write=False)
    return a


def ranges_vector(x, n: int, name: str = "ranges_m") -> np.ndarray:
    """``x`` as a float64 (n,) array for the kernel (fast path: already one, ~0.2 µs)."""
    if type(x) is np.ndarray and x.dtype is _F64 and x.ndim == 1 and x.shape[0] == n:
        return x
    if isinstance(x, (str, bytes)):
        raise InputTypeError(f"{name} must be numeric array-like [m], got {type(x).__name__}")
    arr = as_float_array(x, name)
    if arr.shape != (n,):
        raise InputShapeError(f"{name} must have shape ({n},), one range per beam angle, got {arr.shape}")
    return arr


def check_ranges(r: np.ndarray, name: str = "ranges_m") -> None:
    """Raise for a range vector (float64, 1-D) that holds NaN, infinity or a negative range."""
    status, index = _CHECK_RANGES.entry(r)
    if status:
        raise_for_ranges(status, index, r, name)


def raise_for_ranges(status: int, index: int, arr: np.ndarray, name: str = "ranges_m", n: int | None = None) -> None:
    """Turn a range kernel's status into its typed error: NonFiniteError, or ScanValueError for a negative range.

    ``index`` is the bad reading's flat index (scan ``index // n``, beam ``index % n`` when ``n``
    is given for a (k, n) set of scans).
    """
    where = f"beam {index}" if n is None else f"scan {index // n}, beam {index % n}"
    if status == NEGATIVE:
        value = float(arr.flat[index])
        detail = f"{name} holds a negative range ({value!r} m) at {where}; ranges are >= 0 m and 0 means no echo"
    else:
        detail = f"{name} holds a NaN or infinite value at {where}; use 0 for a beam without echo"
    # a scan's impossible value is the InputValueError of scans (errors.ScanValueError)
    raise error_for_status(status, detail=detail, cls=ScanValueError if status == NEGATIVE else None)


def scan_time(t, previous: float | None) -> float:
    """``t`` [s] as a float, finite and later than ``previous``."""
    if type(t) is not float:
        if isinstance(t, (str, bytes, bool)) or (not np.isscalar(t) and np.ndim(t) != 0):
            raise InputTypeError(f"t must be a number [s], got {type(t).__name__}")
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise InputTypeError(f"t must be a number [s], got {type(t).__name__}") from None
    if not math.isfinite(t):
        raise NonFiniteError(f"t must be finite, got {t}")
    if previous is not None and not t > previous:
        raise ScanValueError(
            f"scan time t = {t!r} s must be later than the previous scan's {previous!r} s (call reset() to start over)"
        )
    return t
