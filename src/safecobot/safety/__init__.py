"""The safety shield's computations: the coworker's reachable occupancy, the robot's fail-safe
braking, ISO/TS 15066 speed-and-separation and power-and-force limiting (pure computation: arrays
and immutable models in, arrays out). Not a certified safety function (docs/safety.md)."""

from .body_regions import (
    REGION_NAMES,
    REGIONS,
    SPECIFIC_AREAS,
    ZONE_NAMES,
    ZONES,
    BodyRegion,
    contact_zones,
    head_start,
    table_zones,
)
from .braking import BrakingConfig, BrakingTrajectory, braking_trajectory, swept_capsules, swept_reach
from .occupancy import REACH_SPEED, WALK_SPEED, OccupancyConfig, capsule_speeds, measured_occupancy, reachable_occupancy
from .pfl import (
    CONTACT_AREA,
    PairLimits,
    PflLimits,
    capsule_pair_limits,
    effective_mass,
    pfl_speed_limit,
    pfl_speed_limits,
    rough_robot_mass,
    transient_speed_limit,
    zone_speed_limit,
)
from .separation import (
    SEPARATION_DTYPE,
    SeparationMargins,
    constant_deceleration_stop,
    protective_distance,
    separation_terms,
    ssm_speed_limit,
)
from .shield import SafetyShield, ShieldConfig, ShieldInfo

__all__ = [
    "REACH_SPEED",
    "WALK_SPEED",
    "OccupancyConfig",
    "capsule_speeds",
    "measured_occupancy",
    "reachable_occupancy",
    # body regions, PFL, separation terms
    "REGION_NAMES",
    "REGIONS",
    "SPECIFIC_AREAS",
    "ZONE_NAMES",
    "ZONES",
    "BodyRegion",
    "contact_zones",
    "head_start",
    "table_zones",
    "CONTACT_AREA",
    "PairLimits",
    "PflLimits",
    "capsule_pair_limits",
    "effective_mass",
    "pfl_speed_limit",
    "pfl_speed_limits",
    "rough_robot_mass",
    "transient_speed_limit",
    "zone_speed_limit",
    "SEPARATION_DTYPE",
    "SeparationMargins",
    "constant_deceleration_stop",
    "protective_distance",
    "separation_terms",
    "ssm_speed_limit",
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
