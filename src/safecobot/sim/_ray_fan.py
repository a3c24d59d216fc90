"""A fan of rays from one point cast against MuJoCo's primitive geoms in a Numba kernel, with culling.

``mujoco.mj_multiRay`` costs about 0.2 µs per ray in the cell, whatever the geoms. A laser
scanner's fan is far more structured: all rays leave one point in one horizontal plane, and a
geom can only be met by the beams that point into its silhouette. :func:`cast_fan` finds, per
geom, the angular interval of beams that can reach it (from its bounding sphere and its oriented
bounding box) and calls MuJoCo's own ``mju_rayGeom`` for those beams only, so distances are
bit-identical to MuJoCo's and a scan of the cell costs 5-10 µs instead of 90-220 µs, most of it
the fixed cost of calling a kernel with 16 arrays and allocating its outputs.

Which geoms a ray sees follows ``mj_ray`` / ``mj_multiRay`` with ``flg_static = 1`` and
``bodyexclude = -1`` (MuJoCo's ``ray_eliminate``), evaluated at every cast as MuJoCo does:

* a geom is invisible if its alpha is 0, where the alpha is the material's
  (``mat_rgba[geom_matid, 3]``) when the geom has a material (``geom_matid >= 0``) and the
  geom's own (``geom_rgba[:, 3]``) otherwise; the geom's rgba does not count once it has a
  material;
* with a ``geomgroup``, a geom is seen only if the flag of its group, clamped to 0..5, is set;
* on top of that, the caller's ``allowed`` mask removes geoms (the robot, for the scanner).

The nearest hit wins; among equal distances the lowest geom id (MuJoCo's loop order, geoms
being stored body by body). Hits farther than ``cutoff`` count as misses.

Only the primitive types that ``mju_rayGeom`` handles are cast here (plane, sphere, capsule,
ellipsoid, cylinder, box); :func:`unsupported_geoms` lists the others a model would make visible
(mesh, height field, SDF), for which callers must use ``mj_multiRay``. Flexes and skins are not
cast either.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

from .._kernel_call import GEOM_TYPE, NONFINITE, OK, SHAPE, Kernel, raise_for_status
from ..errors import InputShapeError, InputTypeError, InputValueError, NonFiniteError
from . import _mjlib as L

#: MuJoCo geom types (``mjtGeom``) that ``mju_rayGeom`` handles.
PLANE, SPHERE, CAPSULE, ELLIPSOID, CYLINDER, BOX = 0, 2, 3, 4, 5, 6
PRIMITIVE_TYPES = (PLANE, SPHERE, CAPSULE, ELLIPSOID, CYLINDER, BOX)
#: Number of geom groups ray casts distinguish (``mjNGROUP``).
N_GROUPS = 6

# Culling margins: the bounds are inflated by these so that rounding in the bounds (and in the
# geom poses' orthonormality) can never cull a beam that mju_rayGeom would report as a hit.
# Testing a few extra beams costs time, never accuracy.
_REL_MARGIN = 1e-9
_ABS_MARGIN = 1e-9  # [m]
_ANG_MARGIN = 1e-9  # [rad]
# |x| <= this for the two in-plane components of a plane's normal: a horizontal ray meets the
# plane's local z with lvec[2] of magnitude < 1e-15 = mjMINVAL, which ray_plane rejects.
_FLAT_NORMAL = 4e-16
_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------------------------- kernel
# The per-ray loops call mju_rayGeom with raw pointers computed from the arrays' base addresses:
# row views (xpos[g], vec[i]) and array arguments to helpers would cost reference-count updates
# per call, which the hundreds of rays per scan would feel. Helpers take scalars or pointers.
_F64P = types.CPointer(types.float64)
_ROW3 = 3 * 8  # bytes per row of an (n, 3) float64 array
_ROW9 = 9 * 8


def _f64_ptr_typer(typingctx, addr):
    """Typing and code of :data:`_f64_ptr`: an integer to a ``double*``."""
    if not isinstance(addr, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(_F64P))

    return _F64P(addr), codegen


#: ``_f64_ptr(addr)`` in a kernel: the integer byte address ``addr`` (``arr.ctypes.data`` + offset)
#: as a ``double*``. Typed Any: Numba's intrinsic wrapper declares the typer's signature, not the call's.
_f64_ptr: Any = intrinsic(_f64_ptr_typer)


@njit(cache=True, inline="always")
def _half_extents(t, s0, s1, s2):
    """Half-sizes [m] of a primitive's local bounding box and the radius of its bounding sphere
    about the geom origin, from ``geom_size`` (s0, s1, s2). The radius is MuJoCo's
    ``geom_rbound``, recomputed from the current size so that an edited size stays bounded."""
    if t == SPHERE:
        return s0, s0, s0, s0
    if t == CAPSULE:
        return s0, s0, s0 + s1, s0 + s1
    if t == ELLIPSOID:
        return s0, s1, s2, max(s0, max(s1, s2))
    if t == CYLINDER:
        return s0, s0, s1, math.sqrt(s0 * s0 + s1 * s1)
    return s0, s1, s2, math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)  # BOX


@njit(cache=True, inline="always")
def _inflate(x):
    """A bound [m] widened by the culling margins."""
    return x * (1.0 + _REL_MARGIN) + _ABS_MARGIN


@njit(cache=True)
def _fan_interval(dx, dy, dz, m0, m1, m2, m3, m4, m5, m6, m7, m8, e0, e1, e2, rad, cutoff):
    """Beams of a horizontal fan that can meet one bounded geom.

    Parameters
    ----------
    dx, dy, dz : float
        Geom origin minus ray origin, world frame [m].
    m0 ... m8 : float
        Geom rotation, row-major (world = mat @ local), i.e. ``geom_xmat[g]``.
    e0, e1, e2, rad : float
        Half-extents of the local bounding box and bounding-sphere radius [m], inflated.
    cutoff : float
        Longest distance of interest [m].

    Returns
    -------
    (code, lo, hi)
        code 0: no beam can meet it; 1: only the beams with world angle in [lo, hi] [rad]
        (hi - lo < pi + margins); 2: any beam.
    """
    # vertical reach: the box's half-height along world z, or the sphere's radius
    hz = abs(m6) * e0 + abs(m7) * e1 + abs(m8) * e2
    if abs(dz) > min(hz, rad):
        return 0, 0.0, 0.0
    r = math.sqrt(max(rad * rad - dz * dz, 0.0))  # the sphere's circle in the scan plane
    h = math.hypot(dx, dy)
    if h - r > cutoff + _ABS_MARGIN:  # all of it farther than cutoff
        return 0, 0.0, 0.0
    if h <= _ABS_MARGIN:  # right above or below the origin
        return 2, 0.0, 0.0
    ux, uy = dx / h, dy / h
    lo, hi = -math.pi, math.pi  # angles relative to the direction u to the geom
    bounded = False
    if h > r:  # origin outside the circle: its silhouette
        beta = math.asin(r / h)
        lo, hi, bounded = -beta, beta, True
    # The box's silhouette: its 8 corners projected on the plane. When all lie in front of the
    # origin (along u), the angle over their convex hull is extreme at a corner, and
    # tan(angle) = cross / dot is monotonic there (2 atan calls instead of 8 atan2).
    tmin, tmax, front = math.inf, -math.inf, True
    for c in range(8):
        s0 = e0 if c & 1 else -e0
        s1 = e1 if c & 2 else -e1
        s2 = e2 if c & 4 else -e2
        qx = dx + m0 * s0 + m1 * s1 + m2 * s2
        qy = dy + m3 * s0 + m4 * s1 + m5 * s2
        dot = qx * ux + qy * uy
        if not dot > 1e-12:
            front = False
            break
        t = (ux * qy - uy * qx) / dot
        tmin = min(tmin, t)
        tmax = max(tmax, t)
    if front:
        lo, hi, bounded = max(lo, math.atan(tmin)), min(hi, math.atan(tmax)), True
    if not bounded:  # origin inside both silhouettes
        return 2, 0.0, 0.0
    if lo > hi:  # the two silhouettes do not overlap
        return 0, 0.0, 0.0
    alpha = math.atan2(dy, dx)
    return 1, alpha + lo - _ANG_MARGIN, alpha + hi + _ANG_MARGIN


@njit(cache=True)
def _cast_beams(k0, k1, order, use_order, g, t, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid):
    """Cast beams k0 <= k < k1 (beam ``order[k]`` if ``use_order``) at geom g.

    Keeps a hit within cutoff that is nearer than the beam's best so far; strictly nearer, so
    the lower geom id wins a tie, as in MuJoCo's loop over geoms.
    """
    for k in range(k0, k1):
        i = int(order[k]) if use_order else k
        x = L.mju_rayGeom(p_pos, p_mat, p_size, p_pnt, _f64_ptr(vec_addr + _ROW3 * i), t, p_nrm)
        if x >= 0.0 and x <= cutoff and (gid[i] < 0 or x < dist[i]):
            dist[i] = x
            gid[i] = g


@njit(cache=True)
def _cast_interval(lo, hi, fan, by_angle, g, t, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid):
    """Cast the beams with world angle in [lo, hi] [rad] (an interval shorter than 2 pi) at geom g.

    Even fans (``fan[0]`` = 1: beam k at angle ``fan[1] + k fan[2]``, modulo 2 pi) index the
    beams from the angle, one beam wider on each side; others binary-search the sorted angles
    (``by_angle[0]``, in [-pi, pi]; beam ``by_angle[1, j]`` has angle ``by_angle[0, j]``).
    The interval is tried shifted by -2 pi, 0 and +2 pi, which covers its wrapping at ±pi.
    """
    n = dist.shape[0]
    order = by_angle[1]
    if fan[0] != 0.0:
        phi0, step = fan[1], fan[2]
        x_lo, x_hi = lo - phi0, hi - phi0  # relative to beam 0
        if step < 0.0:  # mirror, so that beam k lies at +k |step|
            x_lo, x_hi, step = -x_hi, -x_lo, -step
        wrap = math.floor((x_lo + math.pi) / _TWO_PI) * _TWO_PI
        x_lo -= wrap  # now in [-pi, pi)
        x_hi -= wrap
        for s in (-_TWO_PI, 0.0, _TWO_PI):
            k0 = max(int(math.floor((x_lo + s) / step)) - 1, 0)
            k1 = min(int(math.ceil((x_hi + s) / step)) + 2, n)
            _cast_beams(k0, k1, order, False, g, t, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid)
    else:
        ang = by_angle[0]
        for s in (-_TWO_PI, 0.0, _TWO_PI):
            j0 = np.searchsorted(ang, lo + s, side="left")
            j1 = np.searchsorted(ang, hi + s, side="right")
            _cast_beams(j0, j1, order, True, g, t, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid)


@njit(cache=True)
def _layout_ok(pnt, vec, by_angle, fan, xpos, xmat, size, gtype, rgba, matid, group, flags, dist, gid):
    """Shapes consistent, and the arrays read through raw pointers C-contiguous float64."""
    n, ng = vec.shape[0], xpos.shape[0]
    rows = (
        pnt.shape[0] == 3
        and pnt.strides[0] == 8
        and vec.shape[1] == 3
        and vec.strides == (_ROW3, 8)
        and xpos.shape[1] == 3
        and xpos.strides == (_ROW3, 8)
        and xmat.shape[1] == 9
        and xmat.strides == (_ROW9, 8)
        and size.shape[1] == 3
        and size.strides == (_ROW3, 8)
        and pnt.itemsize == 8
        and vec.itemsize == 8
        and xpos.itemsize == 8
        and xmat.itemsize == 8
        and size.itemsize == 8
    )
    counts = (
        xmat.shape[0] == ng
        and size.shape[0] == ng
        and gtype.shape[0] == ng
        and rgba.shape[0] == ng
        and rgba.shape[1] == 4
        and matid.shape[0] == ng
        and group.shape[0] == ng
        and flags.shape[0] == N_GROUPS + ng
        and by_angle.shape[0] == 2
        and by_angle.shape[1] == n
        and fan.shape[0] == 4
        and dist.shape[0] == n
        and gid.shape[0] == n
    )
    return rows and counts


@njit(cache=True)
def cast_fan(
    pnt,
    vec,
    by_angle,
    fan,
    xpos,
    xmat,
    size,
    gtype,
    rgba,
    matid,
    mat_rgba,
    group,
    flags,
    cutoff,
    miss_distance,
    dist,
    gid,
):
    """Nearest visible geom along each ray ``pnt + x vec[i]``, 0 <= x <= cutoff.

    Parameters
    ----------
    pnt : (3,), C-contiguous
        Ray origin, world frame [m].
    vec : (n, 3), C-contiguous
        Unit ray directions, world frame.
    by_angle, fan : (2, n), (4,)
        Fan layout from :func:`fan_layout`; ``fan[3]`` = 1 (every ``vec[i, 2]`` exactly 0)
        enables culling, otherwise every visible geom within reach meets every ray.
    xpos, xmat : (ngeom, 3), (ngeom, 9), C-contiguous
        ``data.geom_xpos`` and ``data.geom_xmat``.
    size, gtype, rgba, matid, mat_rgba, group : model arrays
        ``geom_size`` (C-contiguous), ``geom_type``, ``geom_rgba``, ``geom_matid``, ``mat_rgba``,
        ``geom_group`` (read at every cast, as MuJoCo does).
    flags : (6 + ngeom,) uint8
        The 6 geomgroup flags (all 1 to see every group), then 1 per geom the caller allows.
    cutoff : float
        Longest distance reported [m]; farther hits are misses.
    miss_distance : float
        Distance written for rays that hit nothing (MuJoCo writes -1).
    dist, gid : (n,), (n,) int32
        Output: distance [m] and geom id (-1 for none).

    Returns
    -------
    (status, geom)
        A :class:`~safecobot._kernel_call.Status`: ``OK``; ``NONFINITE`` (pose or size of ``geom``
        not finite, or ``pnt`` if geom is -1); ``GEOM_TYPE`` (``geom`` is visible but no
        primitive); ``SHAPE`` (inconsistent shapes, or an array mju_rayGeom reads that is not
        C-contiguous float64). Outputs are undefined unless the status is ok.
    """
    if not _layout_ok(pnt, vec, by_angle, fan, xpos, xmat, size, gtype, rgba, matid, group, flags, dist, gid):
        return SHAPE, -1
    n = vec.shape[0]
    for i in range(n):
        dist[i] = miss_distance
        gid[i] = -1
    px, py, pz = pnt[0], pnt[1], pnt[2]
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
        return NONFINITE, -1
    planar = fan[3] != 0.0
    nrm = np.empty(3)
    p_pnt, p_nrm, vec_addr = _f64_ptr(pnt.ctypes.data), _f64_ptr(nrm.ctypes.data), vec.ctypes.data
    pos_addr, mat_addr, size_addr = xpos.ctypes.data, xmat.ctypes.data, size.ctypes.data
    order = by_angle[1]
    for g in range(xpos.shape[0]):
        # MuJoCo's ray_eliminate (flg_static = 1, bodyexclude = -1), then the caller's mask
        if flags[N_GROUPS + g] == 0:
            continue
        m = matid[g]
        if (mat_rgba[m, 3] if m >= 0 else rgba[g, 3]) == 0.0:
            continue
        if flags[min(N_GROUPS - 1, max(0, group[g]))] == 0:
            continue
        t = gtype[g]
        if t not in PRIMITIVE_TYPES:
            return GEOM_TYPE, g
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = (
            xmat[g, 0],
            xmat[g, 1],
            xmat[g, 2],
            xmat[g, 3],
            xmat[g, 4],
            xmat[g, 5],
            xmat[g, 6],
            xmat[g, 7],
            xmat[g, 8],
        )
        s0, s1, s2 = size[g, 0], size[g, 1], size[g, 2]
        dx, dy, dz = xpos[g, 0] - px, xpos[g, 1] - py, xpos[g, 2] - pz
        # NaN or inf anywhere makes this NaN
        if (dx + dy + dz + s0 + s1 + s2 + m0 + m1 + m2 + m3 + m4 + m5 + m6 + m7 + m8) * 0.0 != 0.0:
            return NONFINITE, g
        p_pos = _f64_ptr(pos_addr + _ROW3 * g)
        p_mat = _f64_ptr(mat_addr + _ROW9 * g)
        p_size = _f64_ptr(size_addr + _ROW3 * g)
        tt = np.int32(t)
        if t == PLANE:
            # unbounded (MuJoCo's rbound 0): every beam, unless plane and fan are both
            # horizontal, when ray_plane rejects every beam as parallel
            if not (planar and abs(m2) <= _FLAT_NORMAL and abs(m5) <= _FLAT_NORMAL):
                _cast_beams(0, n, order, False, g, tt, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid)
            continue
        e0, e1, e2, rad = _half_extents(t, s0, s1, s2)
        e0, e1, e2, rad = _inflate(e0), _inflate(e1), _inflate(e2), _inflate(rad)
        if not planar:
            if math.sqrt(dx * dx + dy * dy + dz * dz) - rad <= cutoff + _ABS_MARGIN:
                _cast_beams(0, n, order, False, g, tt, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid)
            continue
        code, lo, hi = _fan_interval(dx, dy, dz, m0, m1, m2, m3, m4, m5, m6, m7, m8, e0, e1, e2, rad, cutoff)
        if code == 1:
            _cast_interval(
                lo, hi, fan, by_angle, g, tt, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid
            )
        elif code == 2:
            _cast_beams(0, n, order, False, g, tt, p_pos, p_mat, p_size, p_pnt, vec_addr, p_nrm, cutoff, dist, gid)
    return OK, -1


# ---------------------------------------------------------------------------------------------- Python side
_F1, _F2 = types.Array(types.float64, 1, "C"), types.Array(types.float64, 2, "C")
_I1, _U1 = types.Array(types.int32, 1, "C"), types.Array(types.uint8, 1, "C")
_RGBA = types.Array(types.float32, 2, "C")
#: cast_fan called through the entry point of its one signature (safecobot._kernel_call): a
#: dispatcher would spend ~2 µs resolving the types of its 16 arrays, a third of a culled cast.
_CAST_FAN = Kernel(
    cast_fan,
    _F1,
    _F2,
    _F2,
    _F1,
    _F2,
    _F2,
    _F2,
    _I1,
    _RGBA,
    _I1,
    _RGBA,
    _I1,
    _U1,
    types.float64,
    types.float64,
    _F1,
    _I1,
)


def fan_layout(vec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Culling layout of a fan of directions ``vec`` (n, 3): (by_angle (2, n), fan (4,)).

    ``by_angle`` holds the beam angles ``atan2(y, x)`` sorted ascending [rad] and, below them,
    the beam index of each (as float). ``fan`` = (even, phi0, step, planar): ``planar`` = 1 when
    every z component is exactly 0 (the rays lie in the plane of their origin); ``even`` = 1
    when beam k points at ``phi0 + k step`` [rad] (modulo 2 pi) to within a quarter step and
    the fan spans at most a full turn, as the scanner's fans do, so the kernel can index the
    beams straight from an angle.
    """
    phi = np.arctan2(vec[:, 1], vec[:, 0])
    order = np.argsort(phi, kind="stable")
    by_angle = np.ascontiguousarray(np.vstack((phi[order], order.astype(np.float64))))
    n = phi.shape[0]
    even, phi0, step = False, 0.0, 0.0
    if n >= 2:
        un = np.unwrap(phi)
        step = float((un[-1] - un[0]) / (n - 1))
        phi0 = float(phi[0])
        if step != 0.0 and abs((n - 1) * step) <= 2.0 * math.pi:
            res = np.angle(np.exp(1j * (phi - (phi0 + step * np.arange(n)))))
            even = bool(np.max(np.abs(res)) <= 0.25 * abs(step))
    planar = bool(np.all(vec[:, 2] == 0.0))
    fan = np.array([float(even), phi0 if even else 0.0, step if even else 0.0, float(planar)])
    return by_angle, fan


def visible_geoms(model, geomgroup=None, allowed: np.ndarray | None = None) -> np.ndarray:
    """Geoms a ray sees now, bool (ngeom,): MuJoCo's alpha and group rules (see the module
    docstring) and the caller's ``allowed`` mask."""
    matid = np.asarray(model.geom_matid)
    mat_alpha = model.mat_rgba[np.maximum(matid, 0), 3] if model.nmat else np.zeros(model.ngeom)
    vis = np.where(matid >= 0, mat_alpha, model.geom_rgba[:, 3]) != 0.0
    if geomgroup is not None:
        flags = np.asarray(geomgroup, dtype=np.uint8)
        vis &= flags[np.clip(model.geom_group, 0, N_GROUPS - 1)] != 0
    if allowed is not None:
        vis &= np.asarray(allowed, dtype=bool)
    return vis


def unsupported_geoms(model, geomgroup=None, allowed: np.ndarray | None = None) -> np.ndarray:
    """Ids of visible geoms (:func:`visible_geoms`) that :func:`cast_fan` cannot cast (mesh, hfield, SDF)."""
    vis = visible_geoms(model, geomgroup, allowed)
    return np.flatnonzero(vis & ~np.isin(model.geom_type, PRIMITIVE_TYPES))


def fan_castable(model, geomgroup=None, allowed: np.ndarray | None = None) -> bool:
    """Whether :class:`RayFan` can cast this model: no visible non-primitive geoms and no flexes."""
    return model.nflex == 0 and unsupported_geoms(model, geomgroup, allowed).size == 0


class RayFan:
    """A fixed fan of unit directions bound to one model, cast with :func:`cast_fan`.

    Parameters
    ----------
    model : mujoco.MjModel
    vec : array, shape (n, 3)
        Unit ray directions in the world frame.
    geomgroup : sequence of 6 ints, optional
        Groups the rays see (MuJoCo's ``geomgroup``); None sees every group.
    allowed : array of bool, shape (ngeom,), optional
        False for geoms the rays pass through (on top of MuJoCo's alpha and group rules).

    Raises
    ------
    InputShapeError, NonFiniteError, InputValueError
        If ``vec`` is not a set of finite unit vectors (n, 3), or ``geomgroup`` / ``allowed`` have
        the wrong length.
    InputValueError
        If geoms of a type the kernel cannot cast are visible, or the model has flexes: use
        ``mj_multiRay`` (see :func:`unsupported_geoms`).
    """

    def __init__(self, model, vec, geomgroup=None, allowed: np.ndarray | None = None) -> None:
        v = np.array(vec, dtype=np.float64, order="C")  # own copy: the layout depends on it
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
            raise InputShapeError(f"vec must have shape (n, 3) with n >= 1, got {v.shape}")
        if not np.isfinite(v).all():
            raise NonFiniteError("ray directions hold NaN or infinity")
        norms = np.linalg.norm(v, axis=1)
        if np.max(np.abs(norms - 1.0)) > 1e-9:  # the culling measures cutoff in metres along vec
            raise InputValueError(f"ray directions must be unit vectors, got norms in [{norms.min()}, {norms.max()}]")
        ngeom = model.ngeom
        allow = np.ones(ngeom, dtype=bool) if allowed is None else np.asarray(allowed, dtype=bool)
        if allow.shape != (ngeom,):
            raise InputShapeError(f"allowed must have shape ({ngeom},), got {allow.shape}")
        groups = np.ones(N_GROUPS, dtype=np.uint8) if geomgroup is None else np.asarray(geomgroup, dtype=np.uint8)
        if groups.shape != (N_GROUPS,):
            raise InputShapeError(f"geomgroup must hold {N_GROUPS} flags, got shape {groups.shape}")
        if not fan_castable(model, groups, allow):
            bad = unsupported_geoms(model, groups, allow)
            raise InputValueError(
                f"the fan kernel casts primitive geoms only: visible geoms {bad.tolist()} (types "
                f"{model.geom_type[bad].tolist()}) and {model.nflex} flexes need mj_multiRay"
            )
        self.model, self.n = model, v.shape[0]
        self.vec = v
        self.vec.setflags(write=False)
        self.by_angle, self.fan = fan_layout(v)
        self.flags = np.concatenate((groups != 0, allow)).astype(np.uint8)
        # live model views: edited rgba, groups and sizes count from the next cast, as in MuJoCo
        self._model_args = (
            model.geom_size,
            model.geom_type,
            model.geom_rgba,
            model.geom_matid,
            model.mat_rgba,
            model.geom_group,
            self.flags,
        )
        self._data = None
        self._args: tuple = ()
        self._kernel = _CAST_FAN.compile()  # compiled (or loaded from Numba's cache) now, not at the first cast

    def _bind(self, data) -> None:
        """Cache the kernel's arguments for ``data`` (fetching MjData views costs ~0.2 µs each)."""
        if data.geom_xpos.shape[0] != self.model.ngeom:
            raise InputValueError(
                f"data has {data.geom_xpos.shape[0]} geoms but the model has {self.model.ngeom}: "
                "pass the MjData of the model the rays were built for"
            )
        args: tuple[np.ndarray, ...] = (
            self.vec,
            self.by_angle,
            self.fan,
            data.geom_xpos,
            data.geom_xmat,
            *self._model_args,
        )
        # the entry point trusts these to be laid out as its signature says (they always are)
        for a, want in zip(args, _CAST_FAN.signature[1:14]):
            if a.dtype != np.dtype(str(want.dtype)) or a.ndim != want.ndim or not a.flags.c_contiguous:
                raise InputTypeError(f"unexpected MuJoCo array layout {a.dtype} {a.shape} {a.strides} (want {want})")
        self._args, self._data = args, data

    def cast(self, data, pnt: np.ndarray, cutoff: float, miss_distance: float = -1.0) -> tuple[np.ndarray, np.ndarray]:
        """Distance (n,) [m] and geom id (n,) int32 of the nearest visible geom along each ray (new arrays).

        Parameters
        ----------
        data : mujoco.MjData
            Of this fan's model, after ``mj_kinematics`` (or ``mj_forward``, ``mj_step``).
        pnt : ndarray, shape (3,), float64, C-contiguous
            Ray origin in the world frame [m].
        cutoff : float
            Hits farther than this [m] are misses.
        miss_distance : float
            Distance reported where a ray meets nothing within ``cutoff`` (id -1).

        Raises
        ------
        NonFiniteError
            If ``pnt`` or a visible geom's pose or size is not finite.
        InputValueError
            If ``data`` belongs to another model, or a geom the kernel cannot cast (mesh ...) became
            visible after construction (edited rgba or group).
        """
        if not (type(pnt) is np.ndarray and pnt.dtype == np.float64 and pnt.shape == (3,) and pnt.flags.c_contiguous):
            pnt = np.ascontiguousarray(pnt, dtype=np.float64)  # the kernel reads it through a pointer
            if pnt.shape != (3,):
                raise InputShapeError(f"pnt must be a point of shape (3,) [m], got shape {pnt.shape}")
        status, g, dist, gid = self.cast_status(data, pnt, cutoff, miss_distance)
        if status:
            raise_for_status(status, {"pnt": pnt}, detail=self.status_detail(status, g))
        return dist, gid

    def cast_status(self, data, pnt: np.ndarray, cutoff: float, miss_distance: float = -1.0):
        """Like :meth:`cast` but returns ``(status, geom, dist, gid)`` (:func:`cast_fan`'s status)
        instead of raising, for callers that handle ``GEOM_TYPE`` by falling back; pass a non-zero
        status to ``_kernel_call.raise_for_status`` with :meth:`status_detail`.

        ``pnt`` must be a C-contiguous float64 array of shape (3,): unlike :meth:`cast`, this
        does not check (a scanner's fixed origin is checked once).
        """
        if data is not self._data:
            self._bind(data)
        dist = np.empty(self.n)
        gid = np.empty(self.n, dtype=np.int32)
        status, g = self._kernel(pnt, *self._args, float(cutoff), float(miss_distance), dist, gid)
        return status, g, dist, gid

    def status_detail(self, status: int, g: int) -> str:
        """What a non-zero status of :func:`cast_fan` (about geom ``g``) means for this model: the
        ``detail=`` of ``_kernel_call.raise_for_status`` ("" where the ray origin explains it)."""
        m = self.model
        if status == GEOM_TYPE:
            return (
                f"geom {g} of type {int(m.geom_type[g])} is visible to the rays, but the fan kernel "
                "casts primitive geoms only: use mj_multiRay"
            )
        if status == NONFINITE and g >= 0 and self._data is not None:
            return (
                f"geom {g} has a non-finite pose or size (geom_xpos {self._data.geom_xpos[g].tolist()}, "
                f"geom_size {m.geom_size[g].tolist()}): run mj_kinematics or mj_forward first"
            )
        if status == SHAPE:  # RayFan passes consistent arrays: a changed MuJoCo model
            return "cast_fan got inconsistent shapes or non-contiguous arrays"
        return ""
