"""Geometry: minimum distances between line segments and capsules (thesis sec. 3.1).

A capsule is an axis segment ``p -> u`` swept by a sphere of radius r. Everything is in metres
and in whatever frame the inputs share (the robot base frame in this package).

- :func:`capsule_distance`: one pair, signed distance, closest points and unit normal.
- :func:`pairwise`: every capsule of A against every capsule of B (robot vs human), the distance
  matrix and the closest pair; pass a :class:`PairwiseResult` as ``out=`` in control loops.
- :func:`all_pairs_squared` / :func:`all_pairs`: every two segments / capsules of one set, by the
  QR method (Alg. 3.1) or the Ericson baselines of Table 3.1.

Not a certified safety function: see docs/geometry.md.
"""

from .all_pairs import METHODS, all_pairs, all_pairs_squared
from .capsules import CapsuleDistance, capsule_distance, segment_distance
from .pairwise import PairwiseQuery, PairwiseResult, pack_capsules, pairwise, pairwise_packed

__all__ = [
    "capsule_distance",
    "CapsuleDistance",
    "segment_distance",
    "pairwise",
    "PairwiseResult",
    "pairwise_packed",
    "PairwiseQuery",
    "pack_capsules",
    "all_pairs_squared",
    "all_pairs",
    "METHODS",
]
