"""Power and force limiting: the largest speed at which a transient contact stays within Annex A.

ISO/TS 15066:2016 A.5 equates the energy a contact transfers with what a body region may absorb,

    E = F^2 / (2 k) = (p A)^2 / (2 k) = mu v_rel^2 / 2,   mu = (1/m_H + 1/m_R)^-1

so the relative speed of a transient contact is limited to

    v_rel,max = F_max / sqrt(mu k),   F_max = min(F_t, p_t A)                               (A.5)

with ``F_t``, ``p_t`` the region's transient limits (twice Table A.2), ``k`` and ``m_H`` its body
model (Table A.3, :mod:`.body_regions`) and ``A`` the contact area. Head and face are not
permissible: their limit is 0.

**Robot effective mass.** A.5 suggests ``m_R = M/2 + m_L`` (M the moving mass, m_L payload and
tool), a rough stand-in (:func:`rough_robot_mass`). From the dynamics, the mass a point of the
robot presents along a contact normal n is

    m_R = (n^T J_v M^-1 J_v^T n)^-1

(J_v the (3, n) positional Jacobian of that point, M the joint-space mass matrix): the force
along n per unit acceleration along n the point takes from rest. Its inverse ``w = n^T J_v M^-1
J_v^T n`` is the point's mobility; ``w = 0`` (a point that cannot move along n, the base) gives
``m_R = inf`` and ``mu = m_H``, still a finite limit. The payload ``m_L`` is a point mass at the
TCP, added to the dynamics as ``M + m_L J_tcp^T J_tcp``; a payload's own inertia or a tool
already in the model needs :meth:`~safecobot.robots.RobotModel.with_payload` (then pass 0).
Adding ``m_L`` to ``m_R`` instead would not be conservative for contacts near the base, where the
payload moves faster than the contact point. Not modelled: the motors' reflected rotor inertia
(it raises m_R; the model's link masses do not carry it).

**Contact area.** The pressure limit needs the area the robot presses on. The default
:data:`CONTACT_AREA` = 1 cm^2 is an edge-like contact, smaller than the 1.4 x 1.4 cm probe the
pressure values were measured with; a smaller area only lowers the limit. With it the pressure
governs the chest (240 N), back & shoulders (320 N) and neck; the force governs the others.

``v_rel`` is the closing speed along the contact normal, robot point minus body part.
Not a certified safety function: the limits are as good as the contact model.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import types

from .._checks import as_float_array, finite_array, finite_joint_vector
from .._kernel_call import CONST_VEC, FLOAT, INT_OUT1, MAT, OUT1, PACKED, VEC, Kernel, raise_for_status
from .._settings import number
from ..dynamics import mass_matrix
from ..errors import InputShapeError, InputTypeError, InputValueError, SingularityError
from ..geometry import capsule_distance
from ..kinematics import capsule_table, jacobian
from ..kinematics.jacobian import check_link
from ..robots.model import RobotModel
from . import _pfl_kernels as _K
from .body_regions import REGION_NAMES, REGIONS, ZONE_NAMES, ZONE_REGIONS, ZONES, contact_zones

#: Default contact area [m^2] of the pressure limit: 1 cm^2 (module docstring).
CONTACT_AREA = 1.0e-4

_STIFFNESS = np.array([r.stiffness for r in REGIONS])
_HUMAN_MASS = np.array([r.mass for r in REGIONS])
_FORCE = np.array([r.transient_force for r in REGIONS])
_PRESSURE = np.array([r.transient_pressure for r in REGIONS])
_PERMISSIBLE = np.array([r.permissible for r in REGIONS])
for _a in (_STIFFNESS, _HUMAN_MASS, _FORCE, _PRESSURE, _PERMISSIBLE):
    _a.setflags(write=False)
_PERMISSIBLE_F = _PERMISSIBLE.astype(np.float64)
_MEMBER = ZONE_REGIONS.astype(np.float64)
_PERMISSIBLE_F.setflags(write=False)
_MEMBER.setflags(write=False)
_FORCE_CACHE: dict[float, np.ndarray] = {}
_ROWS = types.Array(types.int64, 1, "C", readonly=True)
# model, q, tcp, payload, links, points, normals, zones, region tables (r,) x 4, member (z, r), outputs (p,) x 3
_LIMITS = Kernel(
    _K.pfl_limits_kernel, PACKED, VEC, CONST_VEC, FLOAT, _ROWS, MAT, MAT, _ROWS, CONST_VEC, CONST_VEC, CONST_VEC,
    CONST_VEC, PACKED, OUT1, OUT1, INT_OUT1,
)  # fmt: skip


class PflLimits(NamedTuple):
    """The transient-contact limit of each contact (:func:`pfl_speed_limits`).

    Attributes
    ----------
    speed : ndarray, shape (p,)
        v_rel,max [m/s], 0 where the contact may meet the head.
    robot_mass : ndarray, shape (p,)
        m_R [kg] along the normal (inf where the point cannot move along it).
    region : ndarray of int64, shape (p,)
        Index in :data:`~.body_regions.REGION_NAMES` of the region that sets the limit.
    """

    speed: np.ndarray
    robot_mass: np.ndarray
    region: np.ndarray


def _area(contact_area) -> float:
    return number("contact_area [m^2]", contact_area, low=0.0, low_open=True)


def transient_speed_limit(force, stiffness, human_mass, robot_mass):
    """``v_rel,max = F / sqrt(mu k)`` [m/s] (A.5), element-wise with broadcasting.

    Parameters
    ----------
    force : float or array_like
        Permissible force F_max [N], >= 0.
    stiffness : float or array_like
        Effective spring constant k [N/m], > 0.
    human_mass, robot_mass : float or array_like
        Effective masses m_H and m_R [kg], > 0; ``robot_mass`` may be inf.

    Returns
    -------
    float or ndarray
        A float for scalar inputs.
    """
    arrays = []
    for name, value, low_open in (
        ("force [N]", force, False),
        ("stiffness [N/m]", stiffness, True),
        ("human_mass [kg]", human_mass, True),
    ):
        a = finite_array(np.atleast_1d(value), (None,) * np.ndim(np.atleast_1d(value)), name)
        if np.any(a <= 0.0 if low_open else a < 0.0):
            raise InputValueError(f"{name} must be {'> 0' if low_open else '>= 0'}, got {np.asarray(value).tolist()}")
        arrays.append(a)
    m_r = _robot_mass(robot_mass)
    f, k, m_h = arrays
    try:
        f, k, m_h, m_r = np.broadcast_arrays(f, k, m_h, m_r)
    except ValueError:
        shapes = [np.shape(x) for x in (force, stiffness, human_mass, robot_mass)]
        raise InputShapeError(f"force, stiffness, human_mass and robot_mass must broadcast, got {shapes}") from None
    inv_mu = 1.0 / m_h + 1.0 / m_r  # 1/inf = 0: a rigid robot leaves mu = m_H
    v = f * np.sqrt(inv_mu / k)
    if all(np.ndim(x) == 0 for x in (force, stiffness, human_mass, robot_mass)):
        return float(v[0])
    return v


def _robot_mass(value) -> np.ndarray:
    """m_R [kg] as a 1-D array: > 0, +inf allowed (a point that cannot move along the normal)."""
    m_r = np.atleast_1d(as_float_array(value, "robot_mass [kg]"))
    if np.any(np.isnan(m_r)) or np.any(m_r <= 0.0):
        raise InputValueError(f"robot_mass [kg] must be > 0 (inf allowed), got {np.asarray(value).tolist()}")
    return m_r


def rough_robot_mass(moving_mass: float, payload: float = 0.0) -> float:
    """A.5's rough robot effective mass ``m_R = M/2 + m_L`` [kg] (M the moving mass, m_L payload and tool)."""
    m = number("moving_mass [kg]", moving_mass, low=0.0, low_open=True)
    return 0.5 * m + number("payload [kg]", payload, low=0.0)


def _region_limits(regions: np.ndarray, robot_mass: np.ndarray, area: float) -> np.ndarray:
    """v_rel,max (p,) for region indices (p,) and m_R (p,); 0 where not permissible."""
    f = np.minimum(_FORCE[regions], _PRESSURE[regions] * area)
    inv_mu = 1.0 / _HUMAN_MASS[regions] + 1.0 / robot_mass
    return np.where(_PERMISSIBLE[regions], f * np.sqrt(inv_mu / _STIFFNESS[regions]), 0.0)


def zone_speed_limit(zone: str, robot_mass: float, contact_area: float = CONTACT_AREA) -> tuple[float, str]:
    """The smallest v_rel,max [m/s] over the regions of a body region or zone, and the region setting it.

    ``zone`` is a name of :data:`~.body_regions.REGION_NAMES` or :data:`~.body_regions.ZONE_NAMES`;
    ``robot_mass`` m_R [kg] > 0 (inf allowed); ``contact_area`` [m^2] > 0.
    """
    names = _names(zone)
    m = _robot_mass(robot_mass)
    if m.shape != (1,):
        raise InputShapeError(f"robot_mass [kg] must be one number, got shape {np.shape(robot_mass)}")
    m_r = float(m[0])
    idx = np.array([REGION_NAMES.index(n) for n in names])
    v = _region_limits(idx, np.full(idx.shape, m_r), _area(contact_area))
    j = int(np.argmin(v))
    return float(v[j]), names[j]


def _names(zone: str) -> tuple[str, ...]:
    if not isinstance(zone, str):
        raise InputTypeError(f"region must be a str, got {type(zone).__name__}")
    if zone in ZONES:
        return ZONES[zone]
    if zone in REGION_NAMES:
        return (zone,)
    raise InputValueError(
        f"region must be a body region ({', '.join(REGION_NAMES)}) or a zone ({', '.join(ZONE_NAMES)}), got {zone!r}"
    )


def _unit(normal, shape: tuple[int | None, ...], name: str = "normal") -> np.ndarray:
    n = finite_array(normal, shape, name)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(norm < 1e-9):
        raise InputValueError(
            f"{name} must be a non-zero vector (a contact direction), got norms {norm.ravel().tolist()}"
        )
    return n / norm


def _dynamics(model: RobotModel, q: np.ndarray, payload: float) -> np.ndarray:
    """Cholesky factor of M(q) + m_L J_tcp^T J_tcp (a point payload at the TCP)."""
    M = mass_matrix(model, q)
    if payload > 0.0:
        Jt = jacobian(model, q)[:3]
        M = M + payload * (Jt.T @ Jt)
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise SingularityError(
            "the mass matrix is not positive definite at this q (check the model's inertia)"
        ) from None


def _mobility(L: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``w = a M^-1 a^T`` (p,) for rows a (p, n) of ``J_v^T n``, with M = L L^T."""
    y = np.linalg.solve(L, a.T)  # L y = a^T  ->  a M^-1 a^T = |y|^2
    return np.einsum("ij,ij->j", y, y)


def _mass_from_mobility(w: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.where(w > 0.0, 1.0 / np.maximum(w, 1e-300), np.inf)


def effective_mass(model: RobotModel, q, link: int, point, normal, payload: float = 0.0) -> float:
    """The robot's effective mass m_R [kg] at a point along a contact normal.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    link : int
        Link 1..n the point moves with.
    point : array_like, shape (3,)
        The point in frame ``link`` [m] (as :func:`safecobot.kinematics.jacobian`).
    normal : array_like, shape (3,)
        Contact direction in the base frame (normalised here; its sign does not matter).
    payload : float
        Point mass m_L [kg] at the TCP, >= 0.

    Returns
    -------
    float
        ``(n^T J_v M^-1 J_v^T n)^-1``; inf where the point cannot move along n.
    """
    qv = finite_joint_vector(q, model.n)
    k = check_link(model, link)
    m_l = number("payload [kg]", payload, low=0.0)
    n = _unit(normal, (3,))
    Jv = jacobian(model, qv, link=k, point=finite_array(point, (3,), "point"))[:3]
    w = _mobility(_dynamics(model, qv, m_l), (Jv.T @ n)[None, :])
    return float(_mass_from_mobility(w)[0])


def pfl_speed_limit(
    model: RobotModel,
    q,
    link: int,
    point,
    normal,
    region: str,
    payload: float = 0.0,
    contact_area: float = CONTACT_AREA,
) -> float:
    """v_rel,max [m/s] of a transient contact of a robot point with a body region (A.5).

    ``region`` is a body region (:data:`~.body_regions.REGION_NAMES`) or a zone
    (:data:`~.body_regions.ZONE_NAMES`: the smallest limit over its regions); ``point`` lies in
    frame ``link``; the rest as :func:`effective_mass`. Head, face (and the ``head`` zone): 0.
    """
    m_r = effective_mass(model, q, link, point, normal, payload)
    return zone_speed_limit(region, m_r, contact_area)[0]


def pfl_speed_limits(
    model: RobotModel,
    q,
    links,
    points,
    normals,
    zones,
    payload: float = 0.0,
    contact_area: float = CONTACT_AREA,
) -> PflLimits:
    """v_rel,max of p contacts at once: one mass matrix, one factorisation, one set of frames.

    Compiled (:mod:`._pfl_kernels`): about 7 µs for 35 contacts of the iiwa (7 robot x 5 human
    capsules) on one core of the development machine, including a payload.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n,)
        Joint positions [rad].
    links : array_like of int, shape (p,)
        Link 0..n each robot point moves with (0: the fixed base, m_R = inf).
    points : array_like, shape (p, 3)
        The robot points, **base frame** [m] (the closest points of the robot capsules).
    normals : array_like, shape (p, 3)
        Contact directions, base frame (normalised here).
    zones : array_like of int, shape (p,)
        Zone index of each contact (:func:`~.body_regions.contact_zones`).
    payload : float
        Point mass m_L [kg] at the TCP, >= 0.
    contact_area : float
        A [m^2] of the pressure limit, > 0.

    Returns
    -------
    PflLimits
        The limit, m_R and the limiting region of each contact.
    """
    m_l = number("payload [kg]", payload, low=0.0)
    force = _effective_force(_area(contact_area))
    if not (
        type(q) is np.ndarray
        and q.dtype == np.float64
        and q.ndim == 1
        and _is_rows(links)
        and _is_rows(zones)
        and type(points) is np.ndarray
        and points.dtype == np.float64
        and points.ndim == 2
        and type(normals) is np.ndarray
        and normals.dtype == np.float64
        and normals.ndim == 2
    ):
        q, links, points, normals, zones = _checked(model, q, links, points, normals, zones)
    c = links.shape[0]
    speed, mass, region = np.empty(c), np.empty(c), np.empty(c, dtype=np.int64)
    status = _LIMITS.entry(
        model.packed, q, model.tcp_point, m_l, links, points, normals, zones, _STIFFNESS, _HUMAN_MASS, force,
        _PERMISSIBLE_F, _MEMBER, speed, mass, region,
    )  # fmt: skip
    if status:
        _checked(model, q, links, points, normals, zones)  # raises the typed error naming the argument
        raise_for_status(status, {"q": q}, detail="the mass matrix is not positive definite at this q")
    return PflLimits(speed, mass, region)


class PairLimits(NamedTuple):
    """The transient-contact limit of every robot capsule against every human capsule
    (:func:`capsule_pair_limits`); arrays of shape (k_r, k_h) unless stated.

    Attributes
    ----------
    speed : ndarray
        v_rel,max [m/s] of a contact between the two (0 where it may meet the head).
    robot_mass : ndarray
        m_R [kg] at the robot's closest surface point along the normal.
    region : ndarray of int64
        The limiting region (:data:`~.body_regions.REGION_NAMES`).
    zone : ndarray of int64
        The zone the contact would meet (:data:`~.body_regions.ZONE_NAMES`).
    distance : ndarray
        Signed distance of the two capsules [m].
    point : ndarray, shape (k_r, k_h, 3)
        The robot's closest surface point, base frame [m] (where its velocity is taken).
    normal : ndarray, shape (k_r, k_h, 3)
        Unit vector from the robot capsule towards the human one: the closing speed is the robot
        point's velocity along it minus the body part's.
    """

    speed: np.ndarray
    robot_mass: np.ndarray
    region: np.ndarray
    zone: np.ndarray
    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray


def capsule_pair_limits(
    model: RobotModel,
    q,
    human,
    zones,
    head_from: float,
    margin=0.0,
    payload: float = 0.0,
    contact_area: float = CONTACT_AREA,
) -> PairLimits:
    """v_rel,max of a contact of each of the robot's capsules with each capsule of the coworker.

    For every pair the closest points (:func:`safecobot.geometry.capsule_distance`) give the
    contact: the robot's surface point and the normal, where on the human capsule's axis it lies
    (so a contact high on an upright capsule meets the head: :func:`~.body_regions.contact_zones`),
    and from them :func:`pfl_speed_limits`. The pairs' distances are computed one by one from
    Python (about 0.2 ms for the iiwa's 4 capsules x 7): for evidence and tests; a shield with its
    own compiled pairwise query passes its contacts to :func:`pfl_speed_limits` (~7 µs).

    Parameters
    ----------
    model : RobotModel
        Its ``capsules`` are the robot side.
    q : array_like, shape (n,)
        Joint positions [rad].
    human : array_like, shape (k_h, 7)
        Human capsules ``[start (3), end (3), radius]``, base frame [m]: the perceived table or
        one instant of the reachable occupancy.
    zones : array_like of int, shape (k_h,)
        Zone of each row (:func:`~.body_regions.table_zones`).
    head_from : float
        Where the head begins on an upright capsule's axis [m] (:func:`~.body_regions.head_start`).
    margin : float or array_like, shape (k_h,)
        How far each row has grown [m] (an occupancy's radius minus the perceived one): the head
        zone begins that much lower.
    payload, contact_area : float
        As :func:`pfl_speed_limits`.
    """
    qv = finite_joint_vector(q, model.n)
    if not model.capsules:
        raise InputValueError("the robot model has no capsules to check")
    h = finite_array(human, (None, 7), "human")
    if np.any(h[:, 6] < 0.0):
        raise InputValueError(f"human capsule radii (column 6) must be >= 0 m, got {h[:, 6].tolist()}")
    kh = h.shape[0]
    z = np.asarray(zones)
    if z.shape != (kh,):
        raise InputShapeError(f"zones must have shape ({kh},) (one per human capsule), got {z.shape}")
    m = np.broadcast_to(finite_array(np.atleast_1d(margin), (None,), "margin"), (kh,)) if kh else np.zeros(0)
    robot = capsule_table(model, qv)
    kr = robot.shape[0]
    links = np.repeat(np.array([c.link for c in model.capsules], dtype=np.int64), kh)
    distance = np.empty((kr, kh))
    point = np.empty((kr, kh, 3))
    normal = np.empty((kr, kh, 3))
    height = np.empty((kr, kh))
    for i in range(kr):
        for j in range(kh):
            d = capsule_distance(robot[i, 0:3], robot[i, 3:6], robot[i, 6], h[j, 0:3], h[j, 3:6], h[j, 6])
            distance[i, j] = d.distance
            point[i, j] = d.point_1 + robot[i, 6] * d.normal
            normal[i, j] = d.normal
            height[i, j] = float(np.linalg.norm(d.point_2 - h[j, 0:3]))
    contact = contact_zones(np.tile(z, kr), height.ravel(), head_from, np.tile(m, kr))
    lim = pfl_speed_limits(
        model, qv, links, point.reshape(-1, 3), normal.reshape(-1, 3), contact, payload, contact_area
    )
    shape = (kr, kh)
    return PairLimits(
        lim.speed.reshape(shape),
        lim.robot_mass.reshape(shape),
        lim.region.reshape(shape),
        contact.reshape(shape),
        distance,
        point,
        normal,
    )


def _is_rows(x) -> bool:
    return type(x) is np.ndarray and x.dtype == np.int64 and x.ndim == 1 and x.flags.c_contiguous


def _effective_force(area: float) -> np.ndarray:
    """F_max = min(F_t, p_t A) (r,) per region [N], cached for the last area."""
    cached = _FORCE_CACHE.get(area)
    if cached is None:
        cached = np.minimum(_FORCE, _PRESSURE * area)
        cached.setflags(write=False)
        _FORCE_CACHE.clear()
        _FORCE_CACHE[area] = cached
    return cached


def _checked(model: RobotModel, q, links, points, normals, zones):
    """The arguments of :func:`pfl_speed_limits` validated (typed errors naming them) and converted."""
    qv = finite_joint_vector(q, model.n)
    lk = np.asarray(links)
    if lk.ndim != 1 or not np.issubdtype(lk.dtype, np.integer):
        raise InputTypeError(f"links must be a 1-D integer array, got {lk.dtype} of shape {lk.shape}")
    p = lk.shape[0]
    if p and (lk.min() < 0 or lk.max() > model.n):
        raise InputValueError(f"links must lie in 0..{model.n}, got {lk.tolist()}")
    pts = finite_array(points, (p, 3), "points")
    n = _unit(normals, (p, 3), "normals")
    z = np.asarray(zones)
    if z.shape != (p,) or not np.issubdtype(z.dtype, np.integer):
        raise InputShapeError(f"zones must be an integer array of shape ({p},), got {z.dtype} of shape {z.shape}")
    if p and (z.min() < 0 or z.max() >= len(ZONE_NAMES)):
        raise InputValueError(f"zones must lie in 0..{len(ZONE_NAMES) - 1}, got {z.tolist()}")
    return qv, np.ascontiguousarray(lk, dtype=np.int64), pts, n, np.ascontiguousarray(z, dtype=np.int64)


__all__ = [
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
]
