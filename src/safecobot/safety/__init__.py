"""The safety shield's computations: the coworker's reachable occupancy, the robot's fail-safe
braking, ISO/TS 15066 speed-and-separation and power-and-force limiting (pure computation: arrays
and immutable models in, arrays out). Not a certified safety function (docs/safety.md)."""

from .braking import BrakingConfig, BrakingTrajectory, braking_trajectory, swept_capsules, swept_reach
from .occupancy import REACH_SPEED, WALK_SPEED, OccupancyConfig, capsule_speeds, measured_occupancy, reachable_occupancy
from .shield import SafetyShield, ShieldConfig, ShieldInfo

__all__ = [
    "REACH_SPEED",
    "WALK_SPEED",
    "OccupancyConfig",
    "capsule_speeds",
    "measured_occupancy",
    "reachable_occupancy",
    # braking and the shield
    "BrakingConfig",
    "BrakingTrajectory",
    "braking_trajectory",
    "swept_capsules",
    "swept_reach",
    "SafetyShield",
    "ShieldConfig",
    "ShieldInfo",
]
