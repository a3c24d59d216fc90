"""Static background of the cell, per beam, learned from scans of the empty cell (spec §2.2 item 5).

Furniture with leg-like sections (table and chair legs, pipes, the robot pedestal) is the classic
false positive of a leg detector. Like leg_detector's ``ScanMask``, the model keeps one range per
beam: the **median** of the beam's echoes over k scans of the empty cell (the minimum, which
ScanMask keeps, is biased towards the scanner by about 2 sigma for k = 30), or +inf where fewer
than ``min_echo_fraction`` of the scans had an echo (no static surface: every echo there is
foreground). The pipeline compares with the nearest background of a beam and its
``dilate_beams`` neighbours, so the edges of furniture do not flicker into the foreground, and a
beam is foreground only when it lies a noise-sized margin (5 sigma of the 20 mm TiM noise by
default) in front of that.

The model is learned once and never adapted (spec §2.2 item 6: a person who stands still would
otherwise be absorbed into the background). Learn it again after the cell changes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..._checks import as_float_array
from ...errors import InputShapeError, ModelError
from . import _kernels as K
from ._validate import raise_for_ranges


class BackgroundModel:
    """Per-beam background ranges [m] (+inf = none) and their dilation.

    Parameters
    ----------
    ranges_m : array_like, shape (n,)
        Background range of each beam [m], > 0, +inf where there is none.
    dilate_beams : int
        Neighbours each side whose nearer background also counts (>= 0).
    """

    def __init__(self, ranges_m, dilate_beams: int = 1) -> None:
        b = np.array(as_float_array(ranges_m, "background ranges_m"), dtype=float, order="C")
        if b.ndim != 1:
            raise InputShapeError(f"background ranges_m must have shape (n,), got {b.shape}")
        if np.isnan(b).any() or (b <= 0.0).any():
            raise ModelError(
                "background ranges_m must be > 0 m (+inf where a beam has no static surface), not NaN, 0 or negative"
            )
        if int(dilate_beams) < 0:
            raise ModelError(f"dilate_beams must be >= 0, got {dilate_beams}")
        self.dilate_beams = int(dilate_beams)
        self.ranges_m = b
        self.ranges_m.setflags(write=False)
        self.dilated = np.empty_like(b)
        K.dilate_min(b, self.dilate_beams, self.dilated)
        self.dilated.setflags(write=False)

    @classmethod
    def empty(cls, n: int) -> BackgroundModel:
        """No background at all (every echo within the clip range is foreground)."""
        return cls(np.full(int(n), np.inf), 0)

    @classmethod
    def learn(
        cls, scans, min_echo_fraction: float = 0.1, dilate_beams: int = 1, n_beams: int | None = None
    ) -> BackgroundModel:
        """Learn from k scans (k, n) [m] of the empty cell (0 = no echo).

        Raises
        ------
        InputShapeError
            Not (k, n) with k >= 1 (or n differs from ``n_beams``).
        NonFiniteError, ScanValueError
            A NaN, infinite or negative reading.
        """
        s = np.ascontiguousarray(as_float_array(scans, "scans"))
        if s.ndim == 1 and n_beams is not None and s.shape[0] == n_beams:
            s = s[None, :]
        if s.ndim != 2 or s.shape[0] < 1 or (n_beams is not None and s.shape[1] != n_beams):
            want = "(k, n)" if n_beams is None else f"(k, {n_beams})"
            raise InputShapeError(f"scans must have shape {want}: k >= 1 scans of the empty cell, got {s.shape}")
        out = np.empty(s.shape[1])
        st, i = K.learn_background(s, float(min_echo_fraction), out)
        if st != K.OK:
            raise_for_ranges(st, i, s, "scans", s.shape[1])
        return cls(out, dilate_beams)

    @property
    def n(self) -> int:
        return self.ranges_m.shape[0]

    def save(self, path) -> Path:
        """Write ``ranges_m`` and ``dilate_beams`` to an ``.npz`` file; returns its path."""
        path = Path(path)
        np.savez(path, ranges_m=self.ranges_m, dilate_beams=self.dilate_beams)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path) -> BackgroundModel:
        """Read a model written by :meth:`save`."""
        with np.load(Path(path)) as f:
            return cls(f["ranges_m"], int(f["dilate_beams"]))
