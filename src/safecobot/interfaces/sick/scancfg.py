"""``LMDscandatacfg``: the content of the scan telegram a TiM5xx sends (SICK's telegram listing, docs/sick-tim.md).

Shared by the client (to configure a device) and the simulated device (to obey it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


@dataclass
class ScanDataConfig:
    """``LMDscandatacfg``: what a scan telegram contains (13 bytes in CoLa B, 12 tokens in CoLa A).

    Order on the wire: output channel (2 x uint8, ``01 00`` = DIST1), remission (0/1), remission
    resolution (0 = 8 bit, 1 = 16 bit), unit (0), encoder (2 x uint8), position (0), device name
    (0/1), comment (0/1), time (0/1), output rate (uint16: every n-th scan is streamed).
    """

    channel: tuple[int, int] = (1, 0)
    remission: int = 0
    resolution: int = 0
    unit: int = 0
    encoder: tuple[int, int] = (0, 0)
    position: int = 0
    device_name: int = 0
    comment: int = 0
    time: int = 0
    output_rate: int = 1

    #: (name, bits) of the parameters in wire order.
    FIELDS: ClassVar[tuple] = (
        ("channel [0]", 8),
        ("channel [1]", 8),
        ("remission", 8),
        ("remission resolution", 8),
        ("unit", 8),
        ("encoder [0]", 8),
        ("encoder [1]", 8),
        ("position", 8),
        ("device name", 8),
        ("comment", 8),
        ("time", 8),
        ("output rate", 16),
    )

    def values(self) -> list[int]:
        return [
            *self.channel,
            self.remission,
            self.resolution,
            self.unit,
            *self.encoder,
            self.position,
            self.device_name,
            self.comment,
            self.time,
            self.output_rate,
        ]

    @classmethod
    def from_values(cls, v: list[int]) -> ScanDataConfig:
        return cls((v[0], v[1]), v[2], v[3], v[4], (v[5], v[6]), v[7], v[8], v[9], v[10], v[11])

    def problem(self) -> str | None:
        """Why the device refuses this configuration, or None."""
        if self.channel != (1, 0):
            return f"output channel must be 01 00 (DIST1, the one echo a TiM5xx has), got {self.channel}"
        for key in ("remission", "resolution", "device_name", "comment", "time"):
            if getattr(self, key) not in (0, 1):
                return f"{key} must be 0 or 1, got {getattr(self, key)}"
        if self.unit != 0 or self.encoder != (0, 0) or self.position != 0:
            return "unit, encoder and position must be 0 on a TiM5xx (it has no encoder input or position block)"
        if self.output_rate < 1:
            return f"output rate must be >= 1 (every n-th scan), got {self.output_rate}"
        return None

    def write(self, w) -> None:
        """Encode the 12 parameters with a :mod:`.codec` writer."""
        for (name, bits), v in zip(self.FIELDS, self.values()):
            w.uint(v, bits, name)

    @classmethod
    def read(cls, r) -> ScanDataConfig:
        """Decode the 12 parameters from a :mod:`.codec` reader (nothing may follow them)."""
        values = [r.uint(bits, name) for name, bits in cls.FIELDS]
        r.expect_end()
        return cls.from_values(values)


__all__ = ["ScanDataConfig"]
