"""Range filtering of one beam fan: clipping, temporal low-pass (eq. 3.11), spatial average (eq. 3.12).

These are the stand-alone forms of the pipeline's first stages (the pipeline runs the same
kernels fused into one call, :func:`._kernels.process_scan`).

*No-echo beams.* A TiM reports 0 where no echo came back (dark clothing, out of range). That is
"unknown", neither free space nor range 0: the low-pass never averages a 0 in (the beam reads
0 for that scan and keeps its filter state for up to ``hold_scans`` scans), and the moving
average skips such beams.

*No smearing.* The low-pass restarts a beam at the new reading when it jumps by more than
``reset_m`` (a leg entering or leaving the beam is a new surface, not noise). The moving average
runs only inside *segments*: runs of beams whose consecutive points lie at most ``gap_m`` apart
(Euclidean) with at most ``max_hole_beams`` no-echo beams between them; its window is centred on
the beam and shrinks symmetrically near a segment's ends, so a leg's edge is never averaged
with the wall behind it and the minimum of a leg stays at its angle. Eq. 3.12 is the recursive
(running-sum) form of a trailing n-beam average; the centred window is that average shifted by
(n - 1) / 2 beams, evaluated directly because n is small.
"""

from __future__ import annotations

import math

import numpy as np

from ..._checks import check_out
from ..._kernel_call import FLOAT, INT, INT_OUT1, OUT1, VEC, Kernel
from ...errors import ConfigurationError, InputValueError
from . import _kernels as K
from ._validate import beam_angles, check_ranges, ranges_vector

# ranges, clip, alpha, reset, hold, state, age, out (n,)
_LOWPASS = Kernel(K.temporal_lpf, VEC, FLOAT, FLOAT, FLOAT, FLOAT, OUT1, OUT1, OUT1)
# ranges, cos, sin, gap, holes, labels, first, last (n,)
_SEGMENT = Kernel(K.segment, VEC, OUT1, OUT1, FLOAT, INT, INT_OUT1, INT_OUT1, INT_OUT1)
# ranges, labels, first, last, window, out (n,)
_AVERAGE = Kernel(K.moving_average, VEC, INT_OUT1, INT_OUT1, INT_OUT1, INT, OUT1)


def clip_ranges(ranges_m, clip_m: float) -> np.ndarray:
    """Ranges limited to ``clip_m`` [m] (the thesis clips at 1.4 m); 0 (no echo) stays 0."""
    r = ranges_vector(ranges_m, np.shape(ranges_m)[0] if np.ndim(ranges_m) == 1 else 1)
    check_ranges(r)
    return np.minimum(r, float(clip_m))


class TemporalFilter:
    """Eq. 3.11 per beam, ``r = alpha r_meas + (1 - alpha) r_prev``, with no-echo handling.

    Parameters
    ----------
    n_beams : int
    alpha : float
        Weight of the new reading, (0, 1].
    reset_m : float
        [m] Jump that restarts a beam at the new reading instead of averaging.
    hold_scans : int
        Consecutive no-echo scans after which a beam forgets its value.
    clip_m : float
        [m] Readings beyond are clipped first.
    """

    def __init__(
        self, n_beams: int, alpha: float = 0.7, reset_m: float = 0.10, hold_scans: int = 3, clip_m: float = np.inf
    ) -> None:
        self.n = _integer("n_beams", n_beams, 1)
        self.alpha = _number("alpha", alpha)
        if not 0.0 < self.alpha <= 1.0:
            raise ConfigurationError(f"alpha (eq. 3.11) must lie in (0, 1], got {alpha}")
        self.reset_m = _number("reset_m", reset_m)
        self.hold_scans = _integer("hold_scans", hold_scans, 0)
        self.clip_m = _number("clip_m", clip_m, allow_inf=True)
        if not (self.reset_m > 0.0 and self.clip_m > 0.0):
            raise ConfigurationError(f"reset_m and clip_m must be > 0 m, got {reset_m} and {clip_m}")
        self.state = np.zeros(self.n)
        self.age = np.zeros(self.n)

    def reset(self) -> None:
        """Forget every beam's value (the next scan passes unfiltered)."""
        self.state[:] = 0.0
        self.age[:] = 0.0

    def apply(self, ranges_m, out: np.ndarray | None = None) -> np.ndarray:
        """Filter one scan (n,) [m] (0 = no echo); returns the filtered ranges (0 = unknown)."""
        r = ranges_vector(ranges_m, self.n)
        check_ranges(r)
        out = np.empty(self.n) if out is None else check_out(out, (self.n,))
        _LOWPASS.entry(r, self.clip_m, self.alpha, self.reset_m, float(self.hold_scans), self.state, self.age, out)
        return out


def _segmented(ranges_m, angles_rad, gap_m: float, max_hole_beams: int):
    """Validated ranges (n,) and their segmentation: (r, labels, first, last)."""
    a = beam_angles(angles_rad)
    r = ranges_vector(ranges_m, a.shape[0])
    check_ranges(r)
    gap = _number("gap_m", gap_m, kind=InputValueError)
    holes = _integer("max_hole_beams", max_hole_beams, 0, kind=InputValueError)
    if not gap > 0.0:
        raise InputValueError(f"gap_m must be > 0 m, got {gap_m}")
    n = a.shape[0]
    labels, first, last = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    _SEGMENT.entry(r, np.cos(a), np.sin(a), gap, holes, labels, first, last)
    return r, labels, first, last


def segments(ranges_m, angles_rad, gap_m: float = 0.10, max_hole_beams: int = 2) -> np.ndarray:
    """Segment index of every beam (n,) int, -1 for beams without echo (see the module notes)."""
    return _segmented(ranges_m, angles_rad, gap_m, max_hole_beams)[1]


def moving_average(
    ranges_m, angles_rad, n_average: int = 5, gap_m: float = 0.10, max_hole_beams: int = 2
) -> np.ndarray:
    """Eq. 3.12 inside segments, centred window of ``n_average`` (odd) beams; 0 stays 0."""
    window = _integer("n_average", n_average, 1, kind=InputValueError)
    if window % 2 == 0:
        raise InputValueError(f"n_average (eq. 3.12) must be an odd number of beams >= 1, got {n_average}")
    r, labels, first, last = _segmented(ranges_m, angles_rad, gap_m, max_hole_beams)
    out = np.empty(r.shape[0])
    _AVERAGE.entry(r, labels, first, last, window, out)
    return out


def _number(name: str, value, *, allow_inf: bool = False, kind: type[ValueError] = ConfigurationError) -> float:
    if isinstance(value, (bool, np.bool_, str, bytes)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise kind(f"{name} must be a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise kind(f"{name} must be finite, got {v}")
    return v


def _integer(name: str, value, low: int, *, kind: type[ValueError] = ConfigurationError) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < low:
        raise kind(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)
