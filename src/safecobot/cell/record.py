"""The loop's per-cycle record: what it saw, decided and commanded in every cycle.

Preallocated columns that grow by doubling (a real robot's cycle count is not known ahead), so
recording a cycle costs a few array stores. Times are on the loop clock (``Robot.time()``).
"""

from __future__ import annotations

import math

import numpy as np

#: Why a cycle commanded what it did (column ``mode``).
CALIBRATING = 0  # perception not ready yet (IMU calibration, first scans): stand still
CONTROLLING = 1  # the controller's command
HELD_PERCEPTION = 2  # the estimate is not fresh: stand still
HELD_STALE_SOURCE = 3  # a sensor stream went stale: stand still

MODE_NAMES = ("calibrating", "controlling", "held (perception not fresh)", "held (sensor stale)")
#: ``shield_mode`` of a cycle without a shield.
NO_SHIELD = -1


class CycleRecord:
    """Columns, one row per cycle.

    Attributes (arrays of the first :attr:`size` rows, via :meth:`column`)
    ----------------------------------------------------------------------
    t : (c,) loop time at the start of the cycle [s]
    period : (c,) loop time since the previous cycle's start [s] (NaN in the first)
    q : (c, n) measured joint positions [rad]
    qd_cmd : (c, n) commanded joint velocities [rad/s]
    goal : (c, 3) goal point of the TCP, base frame [m]
    d_perceived : (c,) the controller's smallest perceived distance [m] (NaN while it did not run)
    in_zone : (c,) the coworker was in the safety zone (Alg. 3.4)
    active : (c,) collision avoidance on for this cycle's path segment
    mode : (c,) :data:`CALIBRATING`, :data:`CONTROLLING`, :data:`HELD_PERCEPTION`, :data:`HELD_STALE_SOURCE`
    control_us : (c,) wall time of the controller's step [µs] (NaN while it did not run)
    alpha : (c,) the safety shield's scale of the controller's command (1 without a shield)
    shield_mode : (c,) index into :data:`safecobot.safety.shield.MODES` (-1: no shield in this cycle)
    shield_us : (c,) wall time of the shield's step [µs] (NaN without one)
    """

    def __init__(self, n: int, capacity: int = 1024) -> None:
        capacity = max(16, int(capacity))
        self.n = n
        self.size = 0
        self._cols = {
            "t": np.empty(capacity),
            "period": np.empty(capacity),
            "q": np.empty((capacity, n)),
            "qd_cmd": np.empty((capacity, n)),
            "goal": np.empty((capacity, 3)),
            "d_perceived": np.empty(capacity),
            "in_zone": np.empty(capacity, dtype=bool),
            "active": np.empty(capacity, dtype=bool),
            "mode": np.empty(capacity, dtype=np.int8),
            "control_us": np.empty(capacity),
            "alpha": np.empty(capacity),
            "shield_mode": np.empty(capacity, dtype=np.int8),
            "shield_us": np.empty(capacity),
        }

    def _grow(self) -> None:
        for k, a in self._cols.items():
            bigger = np.empty((2 * a.shape[0], *a.shape[1:]), dtype=a.dtype)
            bigger[: a.shape[0]] = a
            self._cols[k] = bigger

    def append(
        self,
        t,
        period,
        q,
        qd_cmd,
        goal,
        d_perceived,
        in_zone,
        active,
        mode,
        control_us,
        alpha=1.0,
        shield_mode=NO_SHIELD,
        shield_us=math.nan,
    ) -> None:
        """Record one cycle."""
        i = self.size
        c = self._cols
        if i == c["t"].shape[0]:
            self._grow()
            c = self._cols
        c["t"][i] = t
        c["period"][i] = period
        c["q"][i] = q
        c["qd_cmd"][i] = qd_cmd
        c["goal"][i] = goal
        c["d_perceived"][i] = d_perceived
        c["in_zone"][i] = in_zone
        c["active"][i] = active
        c["mode"][i] = mode
        c["control_us"][i] = control_us
        c["alpha"][i] = alpha
        c["shield_mode"][i] = shield_mode
        c["shield_us"][i] = shield_us
        self.size = i + 1

    def reserve(self, m: int) -> dict[str, np.ndarray]:
        """Room for ``m`` more rows; returns the column buffers (whole arrays, by name) for a writer
        that fills rows :attr:`size` to ``size + m - 1`` itself (the compiled loop); then :meth:`commit`."""
        while self.size + m > self._cols["t"].shape[0]:
            self._grow()
        return self._cols

    def commit(self, rows: int) -> None:
        """Count ``rows`` rows written after :meth:`reserve` (cycles without a shield: its columns get
        their no-shield values)."""
        i, rows = self.size, int(rows)
        c = self._cols
        c["alpha"][i : i + rows] = 1.0
        c["shield_mode"][i : i + rows] = NO_SHIELD
        c["shield_us"][i : i + rows] = math.nan
        self.size = i + rows

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one column (a view)."""
        return self._cols[name][: self.size]

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every column (copies), e.g. for ``np.savez``."""
        return {k: v[: self.size].copy() for k, v in self._cols.items()}

    def __len__(self) -> int:
        return self.size


__all__ = [
    "CALIBRATING",
    "CONTROLLING",
    "HELD_PERCEPTION",
    "HELD_STALE_SOURCE",
    "MODE_NAMES",
    "NO_SHIELD",
    "CycleRecord",
]
