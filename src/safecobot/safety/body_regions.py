"""ISO/TS 15066:2016 Annex A as data: the biomechanical limits and the body model per body region.

Two tables, in SI units (pressures in Pa = N/m^2, stiffnesses in N/m):

- **Table A.2** (:data:`SPECIFIC_AREAS`): the maximum permissible *quasi-static* pressure ``p_s``
  and force ``F_s`` of each specific area of a body region. For *transient* contact both limits
  are doubled (footnote c of the table); skull, forehead and face have no transient values and
  contact with them is not permissible (A.3.2).
- **Table A.3** (:data:`REGIONS`): each region's effective spring constant ``k`` and effective
  mass ``m_H``, the body model of the transient-contact speed limit (A.5, :mod:`.pfl`).

A :class:`BodyRegion` carries the *smallest* limits over its specific areas: the shield cannot
tell which specific area (sternum or pectoral muscle, dominant or non-dominant hand) a contact
would meet, so it assumes the most sensitive one.

Which regions a contact can meet
--------------------------------
The coworker is a table of capsules (:data:`safecobot.perception.human_capsules.CAPSULE_NAMES`;
the perception's controller table holds the five upper-body rows, then one upright capsule per
person the laser sees but the IMUs do not track). Each capsule row presents a *zone*, a set of
regions (:data:`ZONES`), and the speed limit of a contact is the smallest over the zone's regions:

========================  ==============  ====================================================
capsule                   zone            regions
========================  ==============  ====================================================
torso (below shoulders)   ``trunk``       chest, abdomen, pelvis, back & shoulders
torso (above shoulders)   ``head``        skull & forehead, face, neck: never allowed
upper arms                ``upper_arm``   upper arms & elbows
forearms                  ``forearm``     lower arms & wrists, hands & fingers (the hand is
                                          not a capsule; it lies beyond the wrist, at the
                                          distal end, so any forearm contact may be the hand)
lower legs                ``leg``         thighs & knees (the knee at the top), lower legs
untracked person (below)  ``person``      every region but the head's: arms may be anywhere
untracked person (above)  ``head``        as the torso
========================  ==============  ====================================================

**The head.** The capsule model has no head capsule: the torso capsule (and an untracked
person's upright capsule, on the same axis) runs from the hip to the stature, so its upper end
*is* the head, and the neck lies between the shoulders and the chin. A contact whose closest
point on the axis lies at or above the shoulder (acromial) height is classed ``head``
(:func:`contact_zones`, :func:`head_start`): skull, face and neck cannot be told apart at this
resolution, so the whole band is not permissible, although Table A.2 gives the neck a transient
limit. The assumption behind it is an upright posture; a coworker bending over the robot brings
the head below the shoulder line of the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import finite_array
from .._settings import number
from ..errors import InputTypeError, InputValueError

#: N/cm^2 -> Pa.
_PER_CM2 = 1.0e4
#: N/mm -> N/m.
_PER_MM = 1.0e3
#: Transient contact may reach twice the quasi-static limits (Table A.2, footnote c).
TRANSIENT_FACTOR = 2.0


@dataclass(frozen=True)
class SpecificArea:
    """One row of ISO/TS 15066 Table A.2.

    Attributes
    ----------
    region : str
        One of :data:`REGION_NAMES`.
    area : str
        The specific area, e.g. ``"sternum"``.
    pressure : float
        Quasi-static pressure limit p_s [Pa].
    force : float
        Quasi-static force limit F_s [N].
    """

    region: str
    area: str
    pressure: float
    force: float


def _row(region: str, area: str, p_n_per_cm2: float, f_n: float) -> SpecificArea:
    return SpecificArea(region, area, p_n_per_cm2 * _PER_CM2, float(f_n))


#: ISO/TS 15066:2016 Table A.2 (quasi-static; transient = x2 except skull/forehead/face).
#: Hands: separate rows for the dominant (D) and non-dominant (ND) hand where they differ.
SPECIFIC_AREAS: tuple[SpecificArea, ...] = (
    _row("skull_forehead", "middle of forehead", 130, 130),
    _row("skull_forehead", "temple", 110, 130),
    _row("face", "masticatory muscle", 110, 65),
    _row("neck", "neck muscle", 140, 150),
    _row("neck", "seventh neck muscle", 210, 150),
    _row("back_shoulders", "shoulder joint", 160, 210),
    _row("back_shoulders", "fifth lumbar vertebra", 210, 210),
    _row("chest", "sternum", 120, 140),
    _row("chest", "pectoral muscle", 170, 140),
    _row("abdomen", "abdominal muscle", 140, 110),
    _row("pelvis", "pelvic bone", 210, 180),
    _row("upper_arms_elbows", "deltoid muscle", 190, 150),
    _row("upper_arms_elbows", "humerus", 220, 150),
    _row("lower_arms_wrists", "radial bone", 190, 160),
    _row("lower_arms_wrists", "forearm muscle", 180, 160),
    _row("lower_arms_wrists", "arm nerve", 180, 160),
    _row("hands_fingers", "forefinger pad (D)", 300, 140),
    _row("hands_fingers", "forefinger pad (ND)", 270, 140),
    _row("hands_fingers", "forefinger end joint (D)", 280, 140),
    _row("hands_fingers", "forefinger end joint (ND)", 220, 140),
    _row("hands_fingers", "thenar eminence", 200, 140),
    _row("hands_fingers", "palm (D)", 260, 140),
    _row("hands_fingers", "palm (ND)", 260, 140),
    _row("hands_fingers", "back of the hand (D)", 200, 140),
    _row("hands_fingers", "back of the hand (ND)", 190, 140),
    _row("thighs_knees", "thigh muscle", 250, 220),
    _row("thighs_knees", "kneecap", 220, 220),
    _row("lower_legs", "middle of shin", 220, 130),
    _row("lower_legs", "calf muscle", 210, 130),
)

#: ISO/TS 15066:2016 Table A.3: effective spring constant K [N/mm] and effective mass m_H [kg].
_BODY_MODEL = {
    "skull_forehead": (150, 4.4),
    "face": (75, 4.4),
    "neck": (50, 1.2),
    "back_shoulders": (35, 40.0),
    "chest": (25, 40.0),
    "abdomen": (10, 40.0),
    "pelvis": (25, 40.0),
    "upper_arms_elbows": (30, 3.0),
    "lower_arms_wrists": (40, 2.0),
    "hands_fingers": (75, 0.6),
    "thighs_knees": (50, 75.0),
    "lower_legs": (60, 75.0),
}
#: Regions where no contact is permissible (A.3.2): Table A.2 gives them no transient values.
NOT_PERMISSIBLE = ("skull_forehead", "face")

#: The twelve body regions of Annex A, in table order.
REGION_NAMES: tuple[str, ...] = tuple(_BODY_MODEL)


@dataclass(frozen=True)
class BodyRegion:
    """A body region's limits (Table A.2, smallest over its specific areas) and body model (Table A.3).

    Attributes
    ----------
    name : str
        One of :data:`REGION_NAMES`.
    stiffness : float
        Effective spring constant k [N/m].
    mass : float
        Effective mass m_H [kg].
    pressure, force : float
        Quasi-static limits p_s [Pa] and F_s [N].
    permissible : bool
        False where no contact is allowed (skull & forehead, face).
    """

    name: str
    stiffness: float
    mass: float
    pressure: float
    force: float
    permissible: bool

    @property
    def transient_pressure(self) -> float:
        """Transient pressure limit [Pa]: twice the quasi-static one, 0 where not permissible."""
        return TRANSIENT_FACTOR * self.pressure if self.permissible else 0.0

    @property
    def transient_force(self) -> float:
        """Transient force limit [N]: twice the quasi-static one, 0 where not permissible."""
        return TRANSIENT_FACTOR * self.force if self.permissible else 0.0


def _region(name: str) -> BodyRegion:
    rows = [a for a in SPECIFIC_AREAS if a.region == name]
    k, m = _BODY_MODEL[name]
    return BodyRegion(
        name,
        stiffness=k * _PER_MM,
        mass=float(m),
        pressure=min(a.pressure for a in rows),
        force=min(a.force for a in rows),
        permissible=name not in NOT_PERMISSIBLE,
    )


#: Every body region, in :data:`REGION_NAMES` order.
REGIONS: tuple[BodyRegion, ...] = tuple(_region(name) for name in REGION_NAMES)

#: What a contact point on a capsule can meet (module docstring): zone -> its regions.
ZONES: dict[str, tuple[str, ...]] = {
    "head": ("skull_forehead", "face", "neck"),
    "trunk": ("chest", "abdomen", "pelvis", "back_shoulders"),
    "upper_arm": ("upper_arms_elbows",),
    "forearm": ("lower_arms_wrists", "hands_fingers"),
    "leg": ("thighs_knees", "lower_legs"),
    "person": (
        "back_shoulders",
        "chest",
        "abdomen",
        "pelvis",
        "upper_arms_elbows",
        "lower_arms_wrists",
        "hands_fingers",
        "thighs_knees",
        "lower_legs",
    ),
}
ZONE_NAMES: tuple[str, ...] = tuple(ZONES)
HEAD, TRUNK, UPPER_ARM, FOREARM, LEG, PERSON = range(len(ZONE_NAMES))

#: (zones, regions) membership: ``ZONE_REGIONS[z, r]`` is True when zone z can present region r.
ZONE_REGIONS = np.array([[name in ZONES[z] for name in REGION_NAMES] for z in ZONE_NAMES])
ZONE_REGIONS.setflags(write=False)

#: The zone of each capsule of :data:`safecobot.perception.human_capsules.CAPSULE_NAMES`
#: (the torso's part above the shoulders is ``head``: :func:`contact_zones`).
CAPSULE_ZONES: dict[str, str] = {
    "torso": "trunk",
    "upper_arm_left": "upper_arm",
    "forearm_left": "forearm",
    "upper_arm_right": "upper_arm",
    "forearm_right": "forearm",
    "leg_left": "leg",
    "leg_right": "leg",
}
_TABLE_ZONES = np.array([ZONE_NAMES.index(CAPSULE_ZONES[c]) for c in CAPSULE_ZONES], dtype=np.int64)


def region(name: str) -> BodyRegion:
    """The :class:`BodyRegion` called ``name`` (one of :data:`REGION_NAMES`)."""
    return REGIONS[region_index(name)]


def region_index(name: str) -> int:
    """Index of region ``name`` in :data:`REGIONS`; InputValueError naming the allowed names."""
    if not isinstance(name, str):
        raise InputTypeError(f"region must be a str, got {type(name).__name__}")
    if name not in REGION_NAMES:
        raise InputValueError(f"region must be one of {', '.join(REGION_NAMES)}, got {name!r}")
    return REGION_NAMES.index(name)


def zone_index(name: str) -> int:
    """Index of zone ``name`` in :data:`ZONE_NAMES`; InputValueError naming the allowed names."""
    if not isinstance(name, str):
        raise InputTypeError(f"zone must be a str, got {type(name).__name__}")
    if name not in ZONE_NAMES:
        raise InputValueError(f"zone must be one of {', '.join(ZONE_NAMES)}, got {name!r}")
    return ZONE_NAMES.index(name)


def table_zones(k: int, tracked: int) -> np.ndarray:
    """Zone index (k,) of each row of a perceived capsule table.

    The first ``tracked`` rows are the IMU-tracked coworker in
    :data:`~safecobot.perception.human_capsules.CAPSULE_NAMES` order (0, 5 for the controller's
    upper-body table, or 7 with the lower legs); every row after them is an untracked person
    (``person``). Upright rows (the torso, untracked people) become ``head`` above the
    shoulders through :func:`contact_zones`.
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise InputValueError(f"k (rows of the capsule table) must be an integer >= 0, got {k!r}")
    if tracked not in (0, 5, 7) or tracked > k:
        raise InputValueError(f"tracked must be 0, 5 or 7 rows and <= k = {k}, got {tracked!r}")
    zones = np.full(int(k), PERSON, dtype=np.int64)
    zones[:tracked] = _TABLE_ZONES[:tracked]
    return zones


def head_start(stature: float, acromial_height: float, trochanterion_height: float, torso_radius: float) -> float:
    """Distance [m] along an upright capsule's axis, from its bottom end, where the head zone begins.

    The torso capsule (and an untracked person's) has its axis from ``trochanterion_height +
    torso_radius`` to ``stature - torso_radius`` (:mod:`safecobot.perception.human_capsules`);
    the head zone begins at the shoulder (acromial) height. Pass the fields of a
    :class:`~safecobot.perception.BodyDimensions` [m].
    """
    h = number("stature [m]", stature, low=0.0, low_open=True)
    a = number("acromial_height [m]", acromial_height, low=0.0, low_open=True, high=h, high_open=True)
    t = number("trochanterion_height [m]", trochanterion_height, low=0.0, low_open=True, high=a, high_open=True)
    r = number("torso_radius [m]", torso_radius, low=0.0, low_open=True)
    return max(0.0, a - (t + r))


def contact_zones(zones, axis_height, head_from: float, margin=0.0) -> np.ndarray:
    """The zone (p,) of each contact: ``zones`` with upright rows turned ``head`` near the top.

    Parameters
    ----------
    zones : array_like of int, shape (p,)
        Zone index of the human capsule of each contact (:func:`table_zones`).
    axis_height : array_like, shape (p,)
        Distance [m] of the contact's closest axis point from the capsule's bottom end
        (``s * length`` for the closest-point parameter s in [0, 1]).
    head_from : float
        Where the head begins on the axis [m] (:func:`head_start`).
    margin : float or array_like, shape (p,)
        How far the head may have moved down [m], >= 0 (the growth of a reachable-occupancy
        capsule: ``Z_d + C + v t``); the head zone begins ``margin`` lower.

    Returns
    -------
    ndarray of int64, shape (p,)
        ``HEAD`` for ``trunk``/``person`` rows with ``axis_height >= head_from - margin``.
    """
    z = np.asarray(zones)
    if z.ndim != 1 or not np.issubdtype(z.dtype, np.integer):
        raise InputTypeError(f"zones must be a 1-D integer array, got {z.dtype} of shape {z.shape}")
    if z.size and (z.min() < 0 or z.max() >= len(ZONE_NAMES)):
        raise InputValueError(f"zones must lie in 0..{len(ZONE_NAMES) - 1}, got {z.tolist()}")
    h = finite_array(axis_height, (z.shape[0],), "axis_height")
    m = np.broadcast_to(finite_array(np.atleast_1d(margin), (None,), "margin"), z.shape)
    if np.any(m < 0.0):
        raise InputValueError(f"margin [m] must be >= 0, got {np.asarray(margin).tolist()}")
    start = number("head_from [m]", head_from, low=0.0)
    upright = (z == TRUNK) | (z == PERSON)
    return np.where(upright & (h >= start - m), HEAD, z).astype(np.int64)


__all__ = [
    "FOREARM",
    "HEAD",
    "LEG",
    "NOT_PERMISSIBLE",
    "PERSON",
    "REGIONS",
    "REGION_NAMES",
    "SPECIFIC_AREAS",
    "TRANSIENT_FACTOR",
    "TRUNK",
    "UPPER_ARM",
    "ZONES",
    "ZONE_NAMES",
    "ZONE_REGIONS",
    "CAPSULE_ZONES",
    "BodyRegion",
    "SpecificArea",
    "contact_zones",
    "head_start",
    "region",
    "region_index",
    "table_zones",
    "zone_index",
]
