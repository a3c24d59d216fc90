"""Recording a run: named time series and events in one ``.npz`` file that loads back into numpy.

Each series is a sequence of ``(t, value)`` samples with values of one fixed shape; series may
have different rates (joints at 1 kHz, scans at 15 Hz). Events are timestamped dictionaries of
JSON-able values (mode switches, warnings, missed deadlines).

File layout: a deflated ``.npz`` zip archive of ``.npy`` arrays, never pickles. Per series
``<name>/t`` (k,) float64 [s] and ``<name>/values`` (k, ...) float64; ``__events__``, a 0-d string
holding the events as a JSON list; ``__version__``, a 0-d integer, :data:`RECORDING_VERSION`. A
file without ``__version__`` is read as version 1.
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InputShapeError, NonFiniteError

#: Format version written by :meth:`Recorder.save` and the newest :func:`load_recording` reads.
RECORDING_VERSION = 1
_EVENTS, _VERSION = "__events__", "__version__"
_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")  # a zip archive's first local header, or an empty archive


@dataclass(frozen=True)
class Series:
    """One recorded time series: ``t`` (k,) [s] and ``values`` (k, ...) ."""

    t: np.ndarray
    values: np.ndarray


class Recorder:
    """Collects series and events in memory; :meth:`save` writes them to one file."""

    def __init__(self) -> None:
        self._t: dict[str, list[float]] = {}
        self._v: dict[str, list[np.ndarray]] = {}
        self._shape: dict[str, tuple[int, ...]] = {}
        self.events: list[dict] = []

    def record(self, name: str, t: float, value) -> None:
        """Append one sample of series ``name`` at time ``t`` [s]; every sample must have the same shape."""
        v = np.array(value, dtype=np.float64)  # a copy: callers may reuse their buffers
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"series {name!r}: time must be finite, got {t}")
        times = self._t.get(name)
        if times is None:  # a new series
            self._shape[name], times = v.shape, []
            self._t[name], self._v[name] = times, []
        elif v.shape != self._shape[name]:
            raise InputShapeError(f"series {name!r} holds samples of shape {self._shape[name]}, got {v.shape}")
        times.append(t)
        self._v[name].append(v)

    def record_block(self, name: str, t, values) -> None:
        """Append m samples at once: times ``t`` (m,) [s] and ``values`` (m, ...) (e.g. a 1 kHz sensor log)."""
        t = np.array(t, dtype=np.float64).reshape(-1)
        v = np.array(values, dtype=np.float64)  # a copy: callers may reuse their buffers
        if v.shape[:1] != t.shape:
            raise InputShapeError(f"series {name!r}: {t.shape[0]} times but values of shape {v.shape}")
        shape = self._shape.setdefault(name, v.shape[1:])
        if v.shape[1:] != shape:
            raise InputShapeError(f"series {name!r} holds samples of shape {shape}, got {v.shape[1:]}")
        if not np.isfinite(t).all():
            raise NonFiniteError(f"series {name!r}: times must be finite")
        self._t.setdefault(name, []).extend(t.tolist())
        self._v.setdefault(name, []).extend(v)

    def event(self, t: float, kind: str, **info) -> None:
        """Record an event of type ``kind`` at time ``t`` with JSON-able details."""
        self.events.append({"t": float(t), "kind": str(kind), **info})

    @property
    def names(self) -> list[str]:
        return list(self._t)

    def series(self, name: str) -> Series:
        """The samples recorded so far of ``name``."""
        return Series(np.array(self._t[name]), np.array(self._v[name]).reshape((-1,) + self._shape[name]))

    def save(self, path) -> Path:
        """Write every series and the events to ``path`` (``.npz``); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {}
        for name in self._t:
            s = self.series(name)
            arrays[f"{name}/t"] = s.t
            arrays[f"{name}/values"] = s.values
        arrays[_EVENTS] = np.array(json.dumps(self.events))
        arrays[_VERSION] = np.array(RECORDING_VERSION)
        np.savez_compressed(path, **arrays)
        return path


@dataclass(frozen=True)
class Recording:
    """A loaded recording: ``series[name]`` and ``events``."""

    series: dict[str, Series]
    events: list[dict]

    def __getitem__(self, name: str) -> Series:
        return self.series[name]


def load_recording(path) -> Recording:
    """Read a file written by :meth:`Recorder.save`.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    FileFormatError
        If the file is not such a recording: not an ``.npz`` (zip) archive, truncated or corrupt,
        an entry that holds Python objects (pickles are never loaded), a series without its
        ``t`` or ``values`` array or with arrays of the wrong shapes, unreadable events, or a
        newer format version. ``err.path`` is the file, ``err.where`` the entry.
    """
    path = Path(path)
    with open(path, "rb") as fh:  # FileNotFoundError, IsADirectoryError, PermissionError as they are
        head = fh.read(4)
    if not head.startswith(_ZIP_MAGIC):
        raise _bad(path, "", f"not an .npz archive (it starts with {head!r}, not a zip header)")
    try:
        archive = np.load(path, allow_pickle=False)
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise _bad(path, "", f"not a readable .npz archive (truncated or corrupt: {exc})") from None
    with archive as f:
        entries = set(f.files)
        version = 1
        if _VERSION in entries:
            v = _entry(f, path, _VERSION)
            if v.shape != () or v.dtype.kind not in "iu":
                raise _bad(path, _VERSION, f"the format version must be one integer, got {v.dtype} {v.shape}")
            version = int(v)
        if version > RECORDING_VERSION or version < 1:
            raise _bad(
                path, _VERSION, f"format version {version}; this safecobot reads versions 1 to {RECORDING_VERSION} only"
            )
        names = sorted({k.rsplit("/", 1)[0] for k in entries - {_EVENTS, _VERSION}})
        series = {}
        for n in names:
            for part in ("t", "values"):
                if f"{n}/{part}" not in entries:
                    have = sorted(e for e in entries if e.startswith(n + "/")) or [n]
                    raise _bad(path, f"{n}/{part}", f"series {n!r} has no {part!r} array (found {have})")
            t, values = _entry(f, path, f"{n}/t"), _entry(f, path, f"{n}/values")
            if t.ndim != 1 or t.dtype.kind != "f":
                raise _bad(path, f"{n}/t", f"series {n!r}: times must be a 1-D float array, got {t.dtype} {t.shape}")
            if values.ndim < 1 or values.shape[0] != t.shape[0] or values.dtype.kind not in "fiub":
                raise _bad(
                    path,
                    f"{n}/values",
                    f"series {n!r}: values must be numbers of shape ({t.shape[0]}, ...) like its {t.shape[0]} "
                    f"times, got {values.dtype} {values.shape}",
                )
            series[n] = Series(t, values)
        events: list[dict] = []
        if _EVENTS in entries:
            raw = _entry(f, path, _EVENTS)
            if raw.shape != () or raw.dtype.kind != "U":
                raise _bad(path, _EVENTS, f"events must be one JSON string, got {raw.dtype} {raw.shape}")
            try:
                events = json.loads(str(raw))
            except ValueError as exc:
                raise _bad(path, _EVENTS, f"events are not valid JSON ({exc})") from None
            if not (isinstance(events, list) and all(isinstance(e, dict) for e in events)):
                raise _bad(path, _EVENTS, "events must be a JSON list of objects")
    return Recording(series, events)


def _entry(f, path: Path, name: str) -> np.ndarray:
    """Array ``name`` of the open archive ``f``; FileFormatError where it cannot be read without pickles."""
    try:
        return f[name]
    except ValueError as exc:
        if "pickle" in str(exc) or "Object arrays" in str(exc):
            raise _bad(path, name, f"entry {name!r} holds Python objects; a recording holds numbers only") from None
        raise _bad(path, name, f"entry {name!r} is not a readable array ({exc})") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, KeyError) as exc:
        raise _bad(path, name, f"entry {name!r} is corrupt or truncated ({exc})") from None


def _bad(path: Path, where: str, what: str) -> FileFormatError:
    return FileFormatError(f"{path}: not a safecobot recording: {what}", path=str(path), where=where)
