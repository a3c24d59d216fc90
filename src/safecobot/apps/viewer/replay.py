"""A recorded run as a timeline of :class:`~safecobot.apps.viewer.scene.CellFrame` s (for the time slider).

The viewer reads :class:`~safecobot.sim.Recording` files (``Recorder.save``, ``.npz``) with these
series (all optional but ``joints``; base frame, SI units):

=====================  ==========  ==============================================================
series                 sample      meaning
=====================  ==========  ==============================================================
``joints``             (n,)        joint positions [rad] (the timeline's clock)
``human/capsules``     (k, 7)      coworker capsules (start, end, radius) [m]
``distance/segment``   (2, 3)      minimum-distance segment, robot point first [m]
``path/nominal``       (p, 3)      nominal TCP path [m] (first sample used)
``path/taught``        (3,)        one taught TCP position [m] per sample (those at or before t)
``zone``               (4,)        safety-zone sphere: centre (3), radius [m]
any other              ()          a scalar shown in the metrics panel (last sample at or before t)
=====================  ==========  ==============================================================
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import FileFormatError, InputShapeError, NonFiniteError
from .scene import CellFrame, SafetyZone, cell_frame

STRUCTURED = ("joints", "human/capsules", "distance/segment", "path/nominal", "path/taught", "zone")


class Replay:
    """Frames of a recording at any time of its ``joints`` series.

    Parameters
    ----------
    model : RobotModel
        The robot the recording was made with (its joint count must match).
    recording : Recording
    """

    def __init__(self, model, recording) -> None:
        if "joints" not in recording.series:
            raise FileFormatError(
                f"the recording has no 'joints' series (it has: {', '.join(recording.series) or 'none'})",
                where="joints",
            )
        joints = recording["joints"]
        if joints.values.ndim != 2 or joints.values.shape[1] != model.n:
            raise InputShapeError(
                f"recorded joints have shape {joints.values.shape[1:]}, the robot has {model.n} joints"
            )
        if len(joints.t) == 0:
            raise FileFormatError("the recording's 'joints' series is empty", where="joints")
        if not (np.isfinite(joints.t).all() and np.isfinite(joints.values).all()):
            raise FileFormatError("the recording's 'joints' series contains NaN or inf", where="joints")
        self.model, self.recording = model, recording
        self.t = np.asarray(joints.t, dtype=float)
        self._series = recording.series
        self.scalars = sorted(
            k for k, s in recording.series.items() if k not in STRUCTURED and s.values.ndim == 1 and len(s.t)
        )
        nominal = recording.series.get("path/nominal")
        self.nominal_path = None if nominal is None or len(nominal.t) == 0 else np.asarray(nominal.values[0])

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def _sample(self, name: str, t: float):
        s = self._series.get(name)
        if s is None or len(s.t) == 0:
            return None
        i = int(np.searchsorted(s.t, t, side="right")) - 1
        return None if i < 0 else s.values[i]

    def _taught(self, t: float):
        s = self._series.get("path/taught")
        if s is None:
            return None
        return np.asarray(s.values[: int(np.searchsorted(s.t, t, side="right"))], dtype=float).reshape(-1, 3)

    def frame_at(self, t: float) -> CellFrame:
        """The frame at time ``t`` [s] (clamped to the recording; last sample at or before t)."""
        if not math.isfinite(t):
            raise NonFiniteError(f"t must be finite, got {t}")
        t = min(max(float(t), self.start), self.end)
        q = self._sample("joints", t)
        metrics = {}
        for k in self.scalars:
            v = self._sample(k, t)
            if v is not None and np.isfinite(v):
                metrics[k] = float(v)
        zone = self._sample("zone", t)
        return cell_frame(
            self.model,
            q,
            t=t,
            human=self._sample("human/capsules", t),
            nominal_path=self.nominal_path,
            taught_path=self._taught(t),
            distance_segment=self._sample("distance/segment", t),
            zone=None if zone is None else SafetyZone(tuple(zone[:3]), float(zone[3])),
            metrics=metrics,
        )


__all__ = ["Replay", "STRUCTURED"]
