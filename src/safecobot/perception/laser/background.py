"""Static background of the cell, per beam, learned from scans of the empty cell.

Furniture with leg-like sections (table and chair legs, pipes, the robot pedestal) is the classic
false positive of a leg detector. Like leg_detector's ``ScanMask``, the model keeps one range per
beam: the **median** of the beam's echoes over k scans of the empty cell (the minimum, which
ScanMask keeps, is biased towards the scanner by about 2 sigma for k = 30), or +inf where fewer
than ``min_echo_fraction`` of the scans had an echo (no static surface: every echo there is
foreground). The pipeline compares with the nearest background of a beam and its
``dilate_beams`` neighbours, so the edges of furniture do not flicker into the foreground, and a
beam is foreground only when it lies a noise-sized margin (5 sigma of the 20 mm TiM noise by
default) in front of that.

The model is learned once and never adapted (a person who stands still would
otherwise be absorbed into the background). Learn it again after the cell changes.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..._checks import as_float_array
from ..._kernel_call import FLOAT, INT, OUT1, OUT2, Kernel
from ...errors import ConfigurationError, FileFormatError, InputShapeError, InputValueError, NonFiniteError
from . import _kernels as K
from ._validate import raise_for_ranges

_DILATE = Kernel(K.dilate_min, OUT1, INT, OUT1)  # background (n,), beams each side, out (n,)
_LEARN = Kernel(K.learn_background, OUT2, FLOAT, OUT1)  # scans (k, n), min echo fraction, out (n,)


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
        if np.isnan(b).any():
            raise NonFiniteError(f"background ranges_m holds NaN at beams {np.flatnonzero(np.isnan(b))[:10].tolist()}")
        if (b <= 0.0).any():
            i = int(np.flatnonzero(b <= 0.0)[0])
            raise InputValueError(
                "background ranges_m must be > 0 m (+inf where a beam has no static surface),"
                f" got {float(b[i])} at beam {i}"
            )
        if isinstance(dilate_beams, bool) or not isinstance(dilate_beams, (int, np.integer)) or dilate_beams < 0:
            raise ConfigurationError(f"dilate_beams must be an integer >= 0, got {dilate_beams!r}")
        self.dilate_beams = int(dilate_beams)
        self.ranges_m = b
        self.ranges_m.setflags(write=False)
        self.dilated = np.empty_like(b)
        _DILATE.entry(b, self.dilate_beams, self.dilated)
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
        fraction = float(min_echo_fraction)
        if not 0.0 <= fraction <= 1.0:
            raise InputValueError(f"min_echo_fraction must lie in [0, 1], got {min_echo_fraction}")
        out = np.empty(s.shape[1])
        st, i = _LEARN.entry(s, fraction, out)
        if st:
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
        """Read a model written by :meth:`save`.

        Raises
        ------
        FileNotFoundError
            No such file.
        FileFormatError
            Not an ``.npz`` archive of this model (``ranges_m``, ``dilate_beams``), or values a
            background cannot have.
        """
        path = Path(path)
        try:
            f = np.load(path, allow_pickle=False)
            if not isinstance(f, np.lib.npyio.NpzFile):
                raise FileFormatError(f"{path} holds a single array, not a background model (.npz)", path=str(path))
            with f:
                missing = [k for k in ("ranges_m", "dilate_beams") if k not in f.files]
                if missing:
                    raise FileFormatError(
                        f"{path} is not a background model: it lacks {', '.join(missing)}",
                        path=str(path),
                        where=missing[0],
                    )
                ranges, dilate = f["ranges_m"], f["dilate_beams"]
        except (FileNotFoundError, FileFormatError):
            raise
        except (OSError, EOFError, zipfile.BadZipFile, ValueError) as exc:
            why = (
                "it is not an .npz archive of plain arrays (its content would need unpickling, which is never done)"
                if "pickle" in str(exc)
                else f"the file is corrupt or not an .npz archive ({type(exc).__name__})"
            )
            raise FileFormatError(f"{path} cannot be read as a background model: {why}", path=str(path)) from None
        if ranges.dtype.kind not in "fiu" or dilate.shape != () or dilate.dtype.kind not in "iu":
            raise FileFormatError(
                f"{path}: ranges_m must be numbers and dilate_beams one integer, got {ranges.dtype} and {dilate.dtype}"
                f" {dilate.shape}",
                path=str(path),
            )
        try:
            return cls(ranges, int(dilate))
        except (InputShapeError, InputValueError, ConfigurationError) as exc:
            raise FileFormatError(f"{path}: {exc}", path=str(path), where="ranges_m") from None
