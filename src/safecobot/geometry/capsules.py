"""Signed distance, closest points and contact normal of two capsules (thesis eqs. 3.1-3.9)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._checks import F64
from .._kernel_call import FLOAT, OUT1, VEC, Kernel, raise_for_status
from ..errors import InputTypeError
from . import _capsule_kernels as K
from ._inputs import point
from ._segment_kernels import COORD_LIMIT

_PAIR = Kernel(K.capsule_pair_kernel, VEC, VEC, FLOAT, VEC, VEC, FLOAT, OUT1)
_ND = np.ndarray


class CapsuleDistance(NamedTuple):
    """Result of :func:`capsule_distance`; all vectors in the frame of the inputs.

    Attributes
    ----------
    distance : float
        Signed distance [m]: axis-segment distance minus both radii, negative when the capsules
        overlap (its magnitude is then the penetration depth along ``normal``).
    point_1, point_2 : ndarray, shape (3,)
        Closest points on the axis of capsule 1 and of capsule 2 [m]. The closest surface
        points are ``point_1 + r1 * normal`` and ``point_2 - r2 * normal``.
    normal : ndarray, shape (3,)
        Unit vector from capsule 1 towards capsule 2: ``(point_2 - point_1) / |point_2 - point_1|``,
        or, when the axes touch or cross, the deterministic choice documented in
        docs/geometry.md (common perpendicular of the axes, else midpoint direction, else a
        perpendicular of the longer axis, else +z).
    """

    distance: float
    point_1: np.ndarray
    point_2: np.ndarray
    normal: np.ndarray


def _radius(r, name: str) -> float:
    try:
        value = float(r)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a real number (capsule radius in m), got {type(r).__name__}") from None
    return value


def capsule_distance(p1, u1, r1, p2, u2, r2) -> CapsuleDistance:
    """Minimum signed distance between two capsules by the QR method, with closest points and normal.

    Capsule k is the set of points within ``r_k`` of its axis segment ``p_k -> u_k``
    (``r_k(lambda) = p_k + lambda (u_k - p_k)``, eqs. 3.1-3.2). The axis-segment minimisation of
    eq. 3.4 is solved by the QR method (Alg. 3.1) and, for nearly parallel (angle below ~1e-3 rad)
    or zero-length axes, by exhaustive evaluation of its five candidates; the closest points are
    then refined by one exact projection step and the distance is evaluated from them, so it is
    accurate to the rounding of the coordinates even for touching capsules (eq. 3.3).

    Parameters
    ----------
    p1, u1 : array_like, shape (3,)
        Start and end of the axis of capsule 1 [m]. ``p1 == u1`` gives a sphere.
    r1 : float
        Radius of capsule 1 [m], >= 0 (0 gives a segment).
    p2, u2 : array_like, shape (3,)
        Axis of capsule 2 [m], in the same frame as capsule 1.
    r2 : float
        Radius of capsule 2 [m], >= 0.

    Returns
    -------
    CapsuleDistance
        ``(distance, point_1, point_2, normal)``, see :class:`CapsuleDistance`.

    Raises
    ------
    InputShapeError
        A point is not of shape (3,).
    InputValueError
        A radius is negative.
    InputTypeError
        An input is not numeric.
    NonFiniteError
        An input holds NaN or infinity, or a coordinate beyond ±1e50 m.
    """
    out = np.empty(10)
    if (
        type(p1) is _ND
        and type(u1) is _ND
        and type(p2) is _ND
        and type(u2) is _ND
        and p1.dtype is u1.dtype is p2.dtype is u2.dtype is F64
        and p1.ndim == u1.ndim == p2.ndim == u2.ndim == 1
        and isinstance(r1, float)
        and isinstance(r2, float)
        and not _PAIR.entry(p1, u1, r1, p2, u2, r2, out)
    ):
        return CapsuleDistance(
            out.item(K.C_DIST), out[K.C_P1 : K.C_P1 + 3], out[K.C_P2 : K.C_P2 + 3], out[K.C_N : K.C_N + 3]
        )
    return _capsule_distance_checked(p1, u1, r1, p2, u2, r2, out)


def _capsule_distance_checked(p1, u1, r1, p2, u2, r2, out: np.ndarray) -> CapsuleDistance:
    """Convert and validate every argument, then run the kernel (odd inputs and errors)."""
    a = point(p1, "p1"), point(u1, "u1"), point(p2, "p2"), point(u2, "u2")
    rad = _radius(r1, "r1"), _radius(r2, "r2")
    status = _PAIR.entry(a[0], a[1], rad[0], a[2], a[3], rad[1], out)
    if status:
        named = {"p1": a[0], "u1": a[1], "p2": a[2], "u2": a[3], "r1": rad[0], "r2": rad[1]}
        raise_for_status(status, named, nonnegative=("r1", "r2"), coord_limit=COORD_LIMIT)
    return CapsuleDistance(
        out.item(K.C_DIST), out[K.C_P1 : K.C_P1 + 3], out[K.C_P2 : K.C_P2 + 3], out[K.C_N : K.C_N + 3]
    )


def segment_distance(p1, u1, p2, u2) -> float:
    """Minimum distance between the segments ``p1 -> u1`` and ``p2 -> u2`` [m] (capsules of radius 0).

    Parameters
    ----------
    p1, u1, p2, u2 : array_like, shape (3,)
        Segment end points [m], in one frame.

    Returns
    -------
    float
        Distance >= 0 [m].
    """
    return capsule_distance(p1, u1, 0.0, p2, u2, 0.0).distance


__all__ = ["CapsuleDistance", "capsule_distance", "segment_distance"]
