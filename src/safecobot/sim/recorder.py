"""Recording a run: named time series and events in one ``.npz`` file that loads back into numpy.

Each series is a sequence of ``(t, value)`` samples with values of one fixed shape; series may
have different rates (joints at 1 kHz, scans at 15 Hz). Events are timestamped dictionaries of
JSON-able values (mode switches, warnings, missed deadlines).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputShapeError, NonFiniteError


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
        arrays = {}
        for name in self._t:
            s = self.series(name)
            arrays[f"{name}/t"] = s.t
            arrays[f"{name}/values"] = s.values
        arrays["__events__"] = np.array(json.dumps(self.events))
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
    """Read a file written by :meth:`Recorder.save`."""
    with np.load(Path(path), allow_pickle=False) as f:
        names = sorted({k.rsplit("/", 1)[0] for k in f.files if k != "__events__"})
        series = {n: Series(f[f"{n}/t"], f[f"{n}/values"]) for n in names}
        events = json.loads(str(f["__events__"])) if "__events__" in f.files else []
    return Recording(series, events)
