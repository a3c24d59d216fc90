"""What one avoidance step computed: distances, closest points, repulsion and attraction terms, limits."""

from __future__ import annotations

import numpy as np

from . import _kernels as K
from .limits import LIMIT_EEF, LIMIT_POSITION, LIMIT_VELOCITY


def _vec(name: str, offset: int, doc: str):
    def get(self) -> np.ndarray:
        return self._buf[offset : offset + 3].copy()

    get.__name__ = name
    get.__doc__ = doc
    return property(get)


def _num(name: str, offset: int, doc: str, kind=float):
    def get(self):
        return kind(self._buf[offset])

    get.__name__ = name
    get.__doc__ = doc
    return property(get)


class AvoidanceInfo:
    """The record of one :meth:`AvoidanceController.step` (base frame, SI units).

    The controller returns the same object every step and overwrites it: read what you need
    before the next step, or keep :meth:`copy` (a detached record) or :meth:`as_dict`.
    Vector attributes return new (3,) arrays.

    Attributes
    ----------
    d_min : float
        Minimum signed distance between the robot's and the human's capsules [m] (negative =
        overlap); ``inf`` when no human capsule was given.
    r1, r2 : ndarray (3,)
        Closest points on the robot's and the human's capsule axes [m] (zeros without human).
    s : ndarray (3,)
        Repulsion direction, unit vector from r2 towards r1 (eq. 3.24).
    v_rel : float
        ``(v_robot(r1) - v_human(r2)) . s`` [m/s], negative while approaching.
    v_rel_filtered : float
        v_rel after the low-pass of ``AvoidanceConfig.v_rel_filter``: the value eqs. 3.26 and
        3.27 use [m/s].
    d0 : float
        Influence distance of eq. 3.26 [m].
    v_rep1, v_rep2, c : float
        Eqs. 3.25 (capped at ``v_rep_max``), 3.27 [m/s] and 3.28 [-].
    v_rep : float
        Base repulsion amplitude ``min(v_rep1 + v_rep2, v_rep_max)`` [m/s].
    v_rep_mod : float
        ``gamma v_rep`` [m/s] (Alg. 3.2); ``v_cp_rep = v_rep_mod s``.
    gamma : float
        Reshaping coefficient of this step.
    beta : float
        Attraction scale of eq. 3.32; ``beta_eff = 1 - gamma (1 - beta)`` is the one applied.
    robot_capsule, link, human_capsule : int
        Index of the closest robot capsule in ``model.capsules``, the link it moves with
        (0 = base), index of the closest human capsule; -1 without human capsules.
    human_t : float
        Fraction along the human capsule's axis (start -> end) at which r2 lies.
    limited : int
        Bits of the limits that changed the command: :data:`~safecobot.control.limits.LIMIT_VELOCITY`
        (1), ``LIMIT_POSITION`` (2), ``LIMIT_EEF`` (4); see also the boolean properties.
    in_safety_zone : bool
        ``d_min - d_cr < d0``: the human is in the zone where the repulsion acts (Alg. 3.4).
    eef, error : ndarray (3,)
        EEF (TCP) position p_e and ``e = p_e - p_g`` [m].
    v_att, v_cp_rep : ndarray (3,)
        Attraction velocity applied at the EEF and repulsion velocity at r1 [m/s].
    v_robot, v_human : ndarray (3,)
        Velocity of r1 from the given joint velocities, and of r2 [m/s].
    psi_i : ndarray (3,)
        Quasi-integral term after this step [m/s].
    active : bool
        Mode of this step (collision avoidance on).
    scale : float
        Factor by which the velocity limit and the EEF cap scaled the command (1 = not scaled).
    """

    __slots__ = ("_buf",)

    def __init__(self, buffer: np.ndarray) -> None:
        self._buf = buffer

    d_min = _num("d_min", K.I_DMIN, "Minimum signed capsule distance [m].")
    r1 = _vec("r1", K.I_R1, "Closest point on the robot [m].")
    r2 = _vec("r2", K.I_R2, "Closest point on the human [m].")
    s = _vec("s", K.I_S, "Repulsion direction (eq. 3.24).")
    v_rel = _num("v_rel", K.I_VREL, "Relative velocity along s [m/s].")
    v_rel_filtered = _num("v_rel_filtered", K.I_VREL_F, "Low-passed v_rel used by eqs. 3.26, 3.27 [m/s].")
    d0 = _num("d0", K.I_D0, "Influence distance (eq. 3.26) [m].")
    v_rep1 = _num("v_rep1", K.I_VREP1, "Eq. 3.25, capped [m/s].")
    v_rep2 = _num("v_rep2", K.I_VREP2, "Eq. 3.27 [m/s].")
    c = _num("c", K.I_C, "Eq. 3.28.")
    v_rep = _num("v_rep", K.I_VREP, "Base repulsion amplitude [m/s].")
    v_rep_mod = _num("v_rep_mod", K.I_VREPMOD, "gamma v_rep [m/s].")
    gamma = _num("gamma", K.I_GAMMA, "Reshaping coefficient (Alg. 3.2).")
    beta = _num("beta", K.I_BETA, "Eq. 3.32.")
    beta_eff = _num("beta_eff", K.I_BETA_EFF, "Attraction scale applied, 1 - gamma (1 - beta).")
    robot_capsule = _num("robot_capsule", K.I_ROBOT_CAP, "Closest robot capsule (-1: none).", int)
    link = _num("link", K.I_LINK, "Link of the closest robot capsule (0 = base, -1: none).", int)
    human_capsule = _num("human_capsule", K.I_HUMAN_CAP, "Closest human capsule (-1: none).", int)
    human_t = _num("human_t", K.I_HUMAN_T, "Fraction of r2 along the human capsule.")
    limited = _num("limited", K.I_LIMITED, "Bits of the limits that acted.", int)
    in_safety_zone = _num("in_safety_zone", K.I_IN_ZONE, "d_min - d_cr < d0.", bool)
    eef = _vec("eef", K.I_EEF, "EEF position p_e [m].")
    error = _vec("error", K.I_ERR, "e = p_e - p_g [m].")
    v_att = _vec("v_att", K.I_VATT, "Attraction velocity applied [m/s].")
    v_cp_rep = _vec("v_cp_rep", K.I_VCP, "Repulsion velocity at r1 [m/s].")
    v_robot = _vec("v_robot", K.I_VROBOT, "Robot velocity at r1 [m/s].")
    v_human = _vec("v_human", K.I_VHUMAN, "Human velocity at r2 [m/s].")
    psi_i = _vec("psi_i", K.I_PSI, "Quasi-integral term [m/s].")
    active = _num("active", K.I_ACTIVE, "Collision avoidance on in this step.", bool)
    scale = _num("scale", K.I_SCALE, "Velocity-limit and EEF-cap scale factor.")

    @property
    def limited_velocity(self) -> bool:
        """The joint velocity limits scaled the command."""
        return bool(self.limited & LIMIT_VELOCITY)

    @property
    def limited_position(self) -> bool:
        """A joint position limit clipped the command."""
        return bool(self.limited & LIMIT_POSITION)

    @property
    def limited_eef(self) -> bool:
        """The EEF speed cap scaled the command."""
        return bool(self.limited & LIMIT_EEF)

    def copy(self) -> AvoidanceInfo:
        """A detached record (later steps do not change it)."""
        return AvoidanceInfo(self._buf.copy())

    def as_dict(self) -> dict:
        """Every field as plain Python numbers and lists (for logs and JSON)."""
        out = {}
        for name in _FIELDS:
            v = getattr(self, name)
            out[name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out

    def __repr__(self) -> str:
        return (
            f"AvoidanceInfo(d_min={self.d_min:.4g}, v_rel={self.v_rel:.4g}, v_rep={self.v_rep:.4g}, "
            f"gamma={self.gamma:.4g}, beta={self.beta:.4g}, limited={self.limited})"
        )


_FIELDS = (
    "d_min",
    "r1",
    "r2",
    "s",
    "v_rel",
    "v_rel_filtered",
    "d0",
    "v_rep1",
    "v_rep2",
    "c",
    "v_rep",
    "v_rep_mod",
    "gamma",
    "beta",
    "beta_eff",
    "robot_capsule",
    "link",
    "human_capsule",
    "human_t",
    "limited",
    "in_safety_zone",
    "eef",
    "error",
    "v_att",
    "v_cp_rep",
    "v_robot",
    "v_human",
    "psi_i",
    "active",
    "scale",
)

__all__ = ["AvoidanceInfo"]
