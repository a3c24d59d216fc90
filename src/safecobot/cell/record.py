"""The loop's per-cycle record: what it saw, decided and commanded in every cycle.

Preallocated columns that grow by doubling (a real robot's cycle count is not known ahead), so
recording a cycle costs a few array stores. Times are on the loop clock (``Robot.time()``).
"""

from __future__ import annotations

import math

import numpy as np

from ..safety.separation import SEPARATION_DTYPE, SeparationMargins, separation_terms

#: Why a cycle commanded what it did (column ``mode``).
CALIBRATING = 0  # perception not ready yet (IMU calibration, first scans): stand still
CONTROLLING = 1  # the controller's command
HELD_PERCEPTION = 2  # the estimate is not fresh: stand still
HELD_STALE_SOURCE = 3  # a sensor stream went stale: stand still

MODE_NAMES = ("calibrating", "controlling", "held (perception not fresh)", "held (sensor stale)")
#: ``shield_mode`` of a cycle without a shield.
NO_SHIELD = -1

#: The shield's evidence of a cycle (float32 columns, NaN where the shield declared nothing): the
#: reaction time T_r and its measured parts, the inputs of S_p (ISO/TS 15066 5.5.4) at the limiting
#: robot-coworker pair, and the shield's own smallest distance.
EVIDENCE = (
    "t_r",  # T_r used by the shield [s]: max(perception, IMU) + cycle + robot
    "t_r_perception",  # the newest scan's age plus the laser filter's delay [s]
    "t_r_imu",  # the newest IMU reading's age [s]
    "t_r_cycle",  # the loop's cycle (measured, at least nominal) [s]
    "t_r_robot",  # the robot's reaction (KST: the measured round trip; else its period) [s]
    "v_h",  # the limiting coworker capsule's assumed speed [m/s]
    "v_r",  # the robot's speed towards the coworker at the limiting pair [m/s]
    "t_s",  # T_s: the shield's stopping time [s]
    "b",  # B: braking distance bound v_r T_s [m] (the speed never grows while braking)
    "c",  # C of the limiting coworker capsule [m]
    "z_d",  # Z_d [m]
    "z_r",  # Z_r [m] (the shield's clearance)
    "d_shield",  # the shield's smallest distance of its swept robot to the occupancy [m]
)
#: The limiting pair's capsule indices (int8, -1 where the shield checked nothing).
LIMITING = ("limiting_robot", "limiting_human")


#: The shield's columns: (dtype, value of a cycle without a shield).
_SHIELD_COLUMNS: dict[str, tuple[type, object]] = {
    "alpha": (np.float64, 1.0),
    "shield_mode": (np.int8, NO_SHIELD),
    "shield_us": (np.float64, math.nan),
    **dict.fromkeys(EVIDENCE, (np.float32, math.nan)),
    **dict.fromkeys(LIMITING, (np.int8, -1)),
    "retreating": (np.bool_, False),
}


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
    t_r ... d_shield : (c,) the shield's evidence, :data:`EVIDENCE` (float32; NaN where it declared nothing)
    limiting_robot, limiting_human : (c,) the limiting pair's capsule rows (int8; -1 without a check)
    retreating : (c,) the shield's nominal command moved away from the coworker (never slowed, unchecked)

    :meth:`separation` (and :meth:`as_dict`) add S_p and its terms (:func:`~safecobot.safety.separation_terms`)
    computed from the evidence columns.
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
        }
        # the shield's columns start at their no-shield values: a cycle without a shield writes nothing there
        for k, (dtype, value) in _SHIELD_COLUMNS.items():
            self._cols[k] = np.full(capacity, value, dtype=dtype)

    def _grow(self) -> None:
        for k, a in self._cols.items():
            bigger: np.ndarray
            if k in _SHIELD_COLUMNS:
                dtype, value = _SHIELD_COLUMNS[k]
                bigger = np.full(2 * a.shape[0], value, dtype=dtype)
            else:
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
        evidence: tuple | None = None,
        limiting: tuple[int, int] = (-1, -1),
        retreating: bool = False,
    ) -> None:
        """Record one cycle; ``evidence``: the values of :data:`EVIDENCE` in that order (None: NaN)."""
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
        if shield_mode != NO_SHIELD:  # else the columns hold their no-shield values already
            c["alpha"][i] = alpha
            c["shield_mode"][i] = shield_mode
            c["shield_us"][i] = shield_us
            if evidence is not None:
                for k, v in zip(EVIDENCE, evidence, strict=True):
                    c[k][i] = v
            c["limiting_robot"][i], c["limiting_human"][i] = limiting
            c["retreating"][i] = retreating
        self.size = i + 1

    def reserve(self, m: int) -> dict[str, np.ndarray]:
        """Room for ``m`` more rows; returns the column buffers (whole arrays, by name) for a writer
        that fills rows :attr:`size` to ``size + m - 1`` itself (the compiled loop); then :meth:`commit`."""
        while self.size + m > self._cols["t"].shape[0]:
            self._grow()
        return self._cols

    def commit(self, rows: int) -> None:
        """Count ``rows`` rows written after :meth:`reserve` (cycles without a shield: its columns keep
        the no-shield values they were allocated with)."""
        self.size += int(rows)

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one column (a view)."""
        return self._cols[name][: self.size]

    def separation(self) -> np.ndarray:
        """S_p and its terms per cycle (c,) of :data:`~safecobot.safety.SEPARATION_DTYPE`, from the
        evidence columns (ISO/TS 15066 5.5.4); NaN rows where the shield declared nothing."""
        out = np.empty(self.size, SEPARATION_DTYPE)
        for name in SEPARATION_DTYPE.names or ():
            out[name] = math.nan
        cols = {k: self.column(k).astype(float) for k in EVIDENCE}
        ok = np.all([np.isfinite(cols[k]) for k in ("t_r", "v_h", "v_r", "t_s", "b", "c", "z_d", "z_r")], axis=0)
        # C differs between the tracked coworker and untracked people: one margins set per value
        fixed = np.column_stack([cols["c"], cols["z_d"], cols["z_r"]])
        for key in {tuple(float(x) for x in row) for row in fixed[ok]}:
            rows = ok & np.all(fixed == key, axis=1)
            v_h, v_r, t_r, t_s, b = (cols[k][rows] for k in ("v_h", "v_r", "t_r", "t_s", "b"))
            out[rows] = separation_terms(v_h, v_r, t_r, t_s, b, SeparationMargins(*key))
        return out

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every column (copies), e.g. for ``np.savez``, with S_p and its terms (:meth:`separation`) as
        ``s_p``, ``s_h``, ``s_r``, ``s_s`` (float32)."""
        out = {k: v[: self.size].copy() for k, v in self._cols.items()}
        sep = self.separation()
        for k in ("s_p", "s_h", "s_r", "s_s"):
            out[k] = sep[k].astype(np.float32)
        return out

    def __len__(self) -> int:
        return self.size


__all__ = [
    "CALIBRATING",
    "CONTROLLING",
    "HELD_PERCEPTION",
    "HELD_STALE_SOURCE",
    "MODE_NAMES",
    "NO_SHIELD",
    "EVIDENCE",
    "LIMITING",
    "CycleRecord",
]
