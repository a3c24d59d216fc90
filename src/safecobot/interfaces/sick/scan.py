"""One TiM5xx scan as decoded from an ``LMDscandata`` telegram (:class:`TimScan`).

Units and frames. Ranges are metres (the telegram carries millimetres times the scale factor),
0 where the device saw no echo. ``angles_rad`` follow the ROS convention: the SICK angle minus
90 deg, so the middle beam of a TiM5xx is 0 rad (x forward), angles grow counter-clockwise seen
from above, and the 270 deg field of view spans -135 deg ... +135 deg (SICK: -45 ... 225 deg).
This is the scanner frame of :mod:`safecobot.sim.scanner` too.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field

import numpy as np

from .framing import Dialect

#: SICK angles put 0 deg 90 deg to the right of the middle beam; ROS angles = SICK angles - 90 deg.
SICK_TO_ROS_DEG = -90.0
#: Angles in telegrams are in 1/10000 deg.
ANGLE_UNIT_DEG = 1e-4


@dataclass(frozen=True)
class ScanTime:
    """The optional date/time block of a scan telegram (device clock, no time zone given).

    Attributes
    ----------
    year : int
    month, day, hour, minute, second : int
    microsecond : int
        0 .. 999999.
    """

    year: int
    month: int
    day: int
    hour: int
    minute: int
    second: int
    microsecond: int

    @classmethod
    def from_datetime(cls, t: _dt.datetime) -> ScanTime:
        return cls(t.year, t.month, t.day, t.hour, t.minute, t.second, t.microsecond)

    def to_datetime(self) -> _dt.datetime:
        """As a naive :class:`datetime.datetime` (raises ``ValueError`` for an impossible date)."""
        return _dt.datetime(self.year, self.month, self.day, self.hour, self.minute, self.second, self.microsecond)


@dataclass(frozen=True)
class Encoder:
    """One encoder block of a scan telegram.

    Attributes
    ----------
    position : int
        Encoder position [ticks] (uint32).
    speed : int
        Encoder speed as the device reports it (uint16).
    """

    position: int
    speed: int


@dataclass(frozen=True, eq=False)
class TimScan:
    """A decoded ``LMDscandata`` telegram (poll reply ``sRA`` or stream event ``sSN``).

    Attributes
    ----------
    ranges_m : ndarray of float64, shape (n,)
        Radial distances [m], ``(raw * scale_factor + scale_offset) / 1000``; 0 = no echo / invalid.
    angles_rad : ndarray of float64, shape (n,)
        Beam angles [rad], ROS convention (SICK angle - 90 deg; x forward, CCW).
    rssi : ndarray of int64, shape (n,), or None
        Remission values of the ``RSSI1`` channel (8- or 16-bit), None if the telegram has none.
    rssi_bits : int or None
        8 or 16 (the channel's width), None without RSSI.
    command : str
        ``"sRA"`` (reply to a poll) or ``"sSN"`` (streamed event).
    dialect : Dialect
        The dialect the telegram came in.
    version : int
        Telegram version number (1).
    device_number : int
        Device number as set in SOPAS ET.
    serial_number : int
        Serial number (uint32).
    device_status : tuple of int
        Two status bytes: ``(0, 0)`` OK, ``(0, 1)`` error (LMS: ``(0, 2)``/``(0, 5)`` pollution).
    telegram_counter, scan_counter : int
        uint16 counters (wrap at 0xFFFF).
    time_since_startup_us : int
        Device time at the end of the scan [µs since power-on] (uint32, wraps after ~71.6 min).
    time_of_transmission_us : int
        Device time when the telegram was sent [µs since power-on].
    input_status, output_status : tuple of int
        Two bytes each (digital inputs / outputs; LSB = input/output 1).
    layer_angle : int
        "Reserved byte A" (layer angle of multi-layer devices; 0 on a TiM5xx).
    frequency_hz : float
        Scanning frequency [Hz] (field in 1/100 Hz).
    measurement_frequency_hz : float
        Spot-to-spot frequency [Hz] (field in 100 Hz): 1 / time between beams.
    encoders : tuple of Encoder
    scale_factor, scale_offset : float
        Of the DIST1 channel (1.0 and 0.0 on a TiM5xx).
    start_angle_sick_deg : float
        Angle of the first beam [deg], SICK convention (-45 deg on a TiM5xx).
    angular_step_deg : float
        Angle between beams [deg] (0.3333 or 1.0).
    position_flag : int
        0 (the TiM5xx sends no position block).
    name : str or None
        Device name (``LocationName``), None if the telegram has none.
    comment : str or None
    time : ScanTime or None
        The date/time block, None if not sent.
    event_flag : int
        0 (no event block).
    """

    ranges_m: np.ndarray
    angles_rad: np.ndarray
    rssi: np.ndarray | None
    rssi_bits: int | None
    command: str
    dialect: Dialect
    version: int
    device_number: int
    serial_number: int
    device_status: tuple[int, int]
    telegram_counter: int
    scan_counter: int
    time_since_startup_us: int
    time_of_transmission_us: int
    input_status: tuple[int, int]
    output_status: tuple[int, int]
    layer_angle: int
    frequency_hz: float
    measurement_frequency_hz: float
    encoders: tuple[Encoder, ...]
    scale_factor: float
    scale_offset: float
    start_angle_sick_deg: float
    angular_step_deg: float
    position_flag: int = 0
    name: str | None = None
    comment: str | None = None
    time: ScanTime | None = None
    event_flag: int = 0
    extra_channels: tuple[str, ...] = field(default=())

    @property
    def n_beams(self) -> int:
        return int(self.ranges_m.size)

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask (n,) of beams with an echo."""
        return self.ranges_m > 0.0

    @property
    def scan_period_s(self) -> float:
        """1 / frequency_hz [s] (0 if the telegram says 0 Hz)."""
        return 1.0 / self.frequency_hz if self.frequency_hz > 0 else 0.0

    @property
    def time_increment_s(self) -> float:
        """Time between two beams [s] (0 if the telegram says 0 Hz)."""
        return 1.0 / self.measurement_frequency_hz if self.measurement_frequency_hz > 0 else 0.0

    def points(self) -> np.ndarray:
        """Cartesian points of the beams with an echo, scanner frame (x forward, y left), shape (m, 2) [m]."""
        keep = self.valid
        r, a = self.ranges_m[keep], self.angles_rad[keep]
        return np.column_stack((r * np.cos(a), r * np.sin(a)))

    def __repr__(self) -> str:
        return (
            f"TimScan({self.command}, {self.n_beams} beams, {int(self.valid.sum())} echoes, "
            f"telegram {self.telegram_counter}, scan {self.scan_counter}, {self.frequency_hz:g} Hz, "
            f"t={self.time_since_startup_us} us, CoLa {self.dialect.value})"
        )


__all__ = ["TimScan", "ScanTime", "Encoder", "SICK_TO_ROS_DEG", "ANGLE_UNIT_DEG"]
