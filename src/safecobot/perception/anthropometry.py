"""Body dimensions of the coworker for capsule models (P5 / P50 / P95, men and women).

Every number comes from ANSUR II, the 2012 anthropometric survey of the US Army (Gordon et al.,
*2012 Anthropometric Survey of U.S. Army Personnel: Methods and Summary Statistics*, 2014;
n = 4082 men, 1986 women): percentiles computed with linear interpolation from the public raw
files ``ANSUR_II_MALE_Public.csv`` / ``ANSUR_II_FEMALE_Public.csv``. The capsule radii are derived
from the same percentiles (circumference / 2 pi, or half a breadth).

Caveats carried over from the source: ANSUR II is a young, fit, military population; German or
European design values (DIN 33402-2, ISO 7250) differ. Percentiles do not add up: a body made of
P95 segments is not a P95 body, and the KAN guide recommends P1/P99 for safety distances. These
dimensions size a simulated coworker and the perception model; they are not certified safety data.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

from ..errors import ConfigurationError

#: Where every field of :class:`BodyDimensions` comes from (the ANSUR II measure behind it).
PROVENANCE: dict[str, str] = {
    "stature": "ANSUR II stature",
    "acromial_height": "ANSUR II acromial height (shoulder joint z)",
    "chest_height": "ANSUR II chest height (thesis chest point height l, eq. 3.19)",
    "trochanterion_height": "ANSUR II trochanterion height (hip joint z, approx.)",
    "tibial_height": "ANSUR II tibial height (knee joint z, approx.)",
    "lateral_malleolus_height": "ANSUR II lateral malleolus height (ankle z)",
    "biacromial_breadth": "ANSUR II biacromial breadth (shoulder-joint spacing, thesis 2 d2)",
    "bideltoid_breadth": "ANSUR II bideltoid breadth (outer shoulder width)",
    "acromion_radiale_length": "ANSUR II acromion-radiale length (upper arm, thesis d3)",
    "radiale_stylion_length": "ANSUR II radiale-stylion length (forearm elbow->wrist, thesis d4)",
    "forearm_hand_length": "ANSUR II forearm-hand length (elbow->fingertip)",
    "chest_breadth": "ANSUR II chest breadth",
    "chest_depth": "ANSUR II chest depth",
    "hip_breadth": "ANSUR II hip breadth",
    "span": "ANSUR II span (reach check)",
    "upper_arm_radius": "biceps circumference (flexed) / 2 pi; from the ANSUR II percentile",
    "forearm_radius": "forearm circumference (flexed) / 2 pi; from the ANSUR II percentile",
    "head_radius": "head circumference / 2 pi; from the ANSUR II percentile",
    "torso_radius": "half chest breadth; from the ANSUR II percentile",
    "thigh_radius": "thigh circumference / 2 pi; from the ANSUR II percentile",
    "calf_radius": "calf circumference (max) / 2 pi; from the ANSUR II percentile",
    "ankle_radius": "ankle circumference / 2 pi; from the ANSUR II percentile",
}

SEXES = ("male", "female")
PERCENTILES = (5, 50, 95)

# ANSUR II percentiles in mm, (P5, P50, P95) per sex; order of the fields of BodyDimensions after `percentile`.
_TABLE_MM: dict[str, dict[str, tuple[float, float, float]]] = {
    "male": {
        "stature": (1648, 1755, 1870),
        "acromial_height": (1339, 1439, 1546),
        "chest_height": (1200, 1289, 1387),
        "trochanterion_height": (824, 899, 985),
        "tibial_height": (426, 468, 513),
        "lateral_malleolus_height": (64, 73, 83),
        "biacromial_breadth": (384, 415, 447),
        "bideltoid_breadth": (459, 509, 567),
        "acromion_radiale_length": (307, 335, 365),
        "radiale_stylion_length": (244, 267, 295),
        "forearm_hand_length": (444, 480, 520),
        "chest_breadth": (261, 289, 320),
        "chest_depth": (211, 253, 298),
        "hip_breadth": (308, 344, 387),
        "span": (1680, 1812, 1957),
        "upper_arm_radius": (48, 57, 67),
        "forearm_radius": (44, 49, 55),
        "head_radius": (87, 91, 96),
        "torso_radius": (131, 145, 160),
        "thigh_radius": (85, 99, 115),
        "calf_radius": (55, 62, 71),
        "ankle_radius": (33, 36, 40),
    },
    "female": {
        "stature": (1525, 1626, 1740),
        "acromial_height": (1242, 1332, 1434),
        "chest_height": (1080, 1169, 1266),
        "trochanterion_height": (774, 844, 919),
        "tibial_height": (399, 437, 479),
        "lateral_malleolus_height": (54, 63, 71),
        "biacromial_breadth": (335, 365, 396),
        "bideltoid_breadth": (406, 450, 499),
        "acromion_radiale_length": (283, 311, 340),
        "radiale_stylion_length": (218, 241, 268),
        "forearm_hand_length": (404, 438, 480),
        "chest_breadth": (241, 268, 302),
        "chest_depth": (205, 245, 296),
        "hip_breadth": (311, 353, 400),
        "span": (1529, 1657, 1803),
        "upper_arm_radius": (41, 48, 57),
        "forearm_radius": (37, 42, 47),
        "head_radius": (85, 89, 95),
        "torso_radius": (121, 134, 151),
        "thigh_radius": (84, 98, 113),
        "calf_radius": (52, 59, 67),
        "ankle_radius": (31, 34, 39),
    },
}


@dataclass(frozen=True)
class BodyDimensions:
    """Anthropometric dimensions of one coworker [m]; see :data:`PROVENANCE` for each field.

    Heights are above the floor, standing upright. Build the tabulated bodies with
    :func:`body_dimensions`; a custom body (a measured coworker) can be given field by field or
    with ``dataclasses.replace``. Validation: every length finite and > 0, and the heights ordered
    ``stature > acromial > chest > trochanterion > tibial > malleolus``.

    The dimensions describe the coworker the human model is built for: like every setting given
    when a model or an estimator is built, a bad value raises
    :class:`~safecobot.errors.ConfigurationError` (robot data alone raise ``ModelError``).

    The derived properties are what the capsule model uses (thesis sec. 3.2.2.3): ``d1`` chest
    point to shoulder height, ``d2`` half shoulder width, ``d3`` upper arm, ``d4`` forearm.
    """

    sex: str
    percentile: int | None
    stature: float
    acromial_height: float
    chest_height: float
    trochanterion_height: float
    tibial_height: float
    lateral_malleolus_height: float
    biacromial_breadth: float
    bideltoid_breadth: float
    acromion_radiale_length: float
    radiale_stylion_length: float
    forearm_hand_length: float
    chest_breadth: float
    chest_depth: float
    hip_breadth: float
    span: float
    upper_arm_radius: float
    forearm_radius: float
    head_radius: float
    torso_radius: float
    thigh_radius: float
    calf_radius: float
    ankle_radius: float
    source: str = "custom"

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in ("sex", "percentile", "source"):
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigurationError(f"BodyDimensions.{f.name} must be a number [m], got {type(v).__name__}")
            if not math.isfinite(v) or v <= 0.0:
                raise ConfigurationError(f"BodyDimensions.{f.name} must be finite and > 0 [m], got {v!r}")
        order = (
            "stature",
            "acromial_height",
            "chest_height",
            "trochanterion_height",
            "tibial_height",
            "lateral_malleolus_height",
        )
        for hi, lo in itertools.pairwise(order):
            if getattr(self, hi) <= getattr(self, lo):
                raise ConfigurationError(
                    f"BodyDimensions: {hi} ({getattr(self, hi)} m) must exceed {lo} ({getattr(self, lo)} m)"
                )
        if self.stature - self.trochanterion_height <= 2.0 * self.torso_radius:
            raise ConfigurationError(
                "BodyDimensions: stature - trochanterion_height must exceed 2 torso_radius "
                "(the torso capsule needs a positive axis length)"
            )
        if self.hip_breadth <= 2.0 * self.calf_radius:
            raise ConfigurationError("BodyDimensions: hip_breadth must exceed 2 calf_radius (the legs would overlap)")

    # --- derived quantities of the capsule model (thesis sec. 3.2.2.3) ---
    @property
    def d1(self) -> float:
        """Chest point to shoulder height [m]: ``acromial_height - chest_height`` (thesis d1)."""
        return self.acromial_height - self.chest_height

    @property
    def d2(self) -> float:
        """Half the shoulder-joint spacing [m]: ``biacromial_breadth / 2`` (thesis d2)."""
        return 0.5 * self.biacromial_breadth

    @property
    def d3(self) -> float:
        """Upper arm, shoulder to elbow [m]: ``acromion_radiale_length`` (thesis d3)."""
        return self.acromion_radiale_length

    @property
    def d4(self) -> float:
        """Forearm, elbow to wrist [m]: ``radiale_stylion_length`` (thesis d4)."""
        return self.radiale_stylion_length

    @property
    def arm_reach(self) -> float:
        """Shoulder-to-wrist distance of the straight arm [m]: ``d3 + d4``."""
        return self.d3 + self.d4

    @property
    def leg_length(self) -> float:
        """Hip to ankle joint [m]: ``trochanterion_height - lateral_malleolus_height``."""
        return self.trochanterion_height - self.lateral_malleolus_height

    @property
    def leg_spacing(self) -> float:
        """Lateral distance between the two leg axes, standing [m].

        Model assumption (not an ANSUR measure): the outer side of each calf lines up with the
        outer hip, so the axes sit ``hip_breadth - 2 calf_radius`` apart (0.22 m for P50 men).
        """
        return self.hip_breadth - 2.0 * self.calf_radius

    @property
    def label(self) -> str:
        """A short name, e.g. ``"ANSUR II male P50"``."""
        return self.source if self.percentile is None else f"ANSUR II {self.sex} P{self.percentile}"


def body_dimensions(percentile: int = 50, sex: str = "male") -> BodyDimensions:
    """Tabulated ANSUR II body of a percentile and sex.

    Parameters
    ----------
    percentile : {5, 50, 95}
        P5 / P50 (default) / P95, applied to every measure (percentiles do not add up: see the
        module notes).
    sex : {"male", "female"}

    Returns
    -------
    BodyDimensions
        Lengths in metres.

    Raises
    ------
    ConfigurationError
        For a percentile or sex that the table does not hold.
    """
    if sex not in SEXES:
        raise ConfigurationError(f"sex must be one of {SEXES}, got {sex!r}")
    if isinstance(percentile, bool) or percentile not in PERCENTILES:
        raise ConfigurationError(f"percentile must be one of {PERCENTILES}, got {percentile!r}")
    col = PERCENTILES.index(percentile)
    values = {name: row[col] / 1000.0 for name, row in _TABLE_MM[sex].items()}
    return BodyDimensions(sex=sex, percentile=percentile, source="ANSUR II (Gordon et al. 2014)", **values)


__all__ = ["BodyDimensions", "body_dimensions", "PROVENANCE", "SEXES", "PERCENTILES"]
