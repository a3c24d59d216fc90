"""People from a 2-D laser scanner at leg height (thesis sec. 3.2.1, eqs. 3.11-3.14, 3.20).

>>> from safecobot.perception.laser import LaserConfig, LaserPipeline
>>> pipe = LaserPipeline(scan.angles, LaserConfig(), scanner_in_base=(0.63, 0.63, 0.785))  # doctest: +SKIP
>>> pipe.learn_background(empty_cell_scans)                                              # doctest: +SKIP
>>> det = pipe.process(scan.ranges, scan.time)                                           # doctest: +SKIP
>>> [(p.track_id, p.torso_xy) for p in det.people]                                       # doctest: +SKIP

Modules, one concept each: :mod:`.config` (parameters and leg sizes), :mod:`.filters` (clipping,
eqs. 3.11, 3.12), :mod:`.background` (static background model), :mod:`.legs` (clusters, minima
split, leg centres, eq. 3.13), :mod:`.people` (pairing, eq. 3.14, tracking), :mod:`.mounting`
(eq. 3.20), :mod:`.pipeline` (all of it per scan). Pure computation: numpy and Numba.

Not a certified safety function: the TiM5xx is a measuring scanner, not a safety-rated sensor,
and this detector is tested on the twin only. See docs/laser-perception.md.
"""

from ...errors import ScanValueError
from .background import BackgroundModel
from .config import LEG_CENTRE_METHODS, MOUNTING_RANGE, LaserConfig, leg_radius_range
from .filters import TemporalFilter, clip_ranges, moving_average, segments
from .legs import KIND_LEG, KIND_MERGED, LegCandidates, find_legs
from .mounting import ScannerMount
from .people import PeopleTracker, PersonDetection, pair_legs
from .pipeline import LaserDetections, LaserPipeline

__all__ = [
    "LaserConfig",
    "LaserPipeline",
    "LaserDetections",
    "PersonDetection",
    "BackgroundModel",
    "LegCandidates",
    "find_legs",
    "PeopleTracker",
    "pair_legs",
    "ScannerMount",
    "TemporalFilter",
    "clip_ranges",
    "moving_average",
    "segments",
    "leg_radius_range",
    "LEG_CENTRE_METHODS",
    "MOUNTING_RANGE",
    "KIND_LEG",
    "KIND_MERGED",
    "ScanValueError",
]
