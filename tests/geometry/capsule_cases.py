"""Shared cases for the geometry tests: random sets and hypothesis strategies for degenerate pairs."""

from __future__ import annotations

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

#: Applied per test (never as a global profile, which would change other packages' tests).
GEOMETRY_SETTINGS = settings(max_examples=150, deadline=None, derandomize=True)

EPS = np.finfo(float).eps

coord = st.floats(-100.0, 100.0, allow_nan=False, allow_infinity=False, width=64)
vec3 = st.tuples(coord, coord, coord).map(lambda v: np.array(v, dtype=float))
grid3 = st.tuples(*[st.integers(-3, 3)] * 3).map(lambda v: np.array(v, dtype=float))

KINDS = (
    "parallel",
    "anti-parallel",
    "collinear",
    "near-parallel",
    "zero-length-1",
    "zero-length-2",
    "zero-both",
    "touching",
    "crossing",
    "grid",
    "tiny",
)


def _perpendicular(v, w):
    """A unit vector perpendicular to v (built from the helper w, or an axis when w is parallel)."""
    n = np.cross(v, w)
    if np.linalg.norm(n) < 1e-9 * max(np.linalg.norm(v), 1.0):
        n = np.cross(v, [1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 * np.linalg.norm(v) else np.cross(v, [0.0, 1.0, 0.0])
    norm = np.linalg.norm(n)
    return n / norm if norm > 0 else np.array([0.0, 0.0, 1.0])


@st.composite
def degenerate_pair(draw, kinds=KINDS):
    """(kind, p1, u1, p2, u2): a segment pair of one of the awkward configurations."""
    kind = draw(st.sampled_from(kinds))
    p1, u1 = draw(vec3), draw(vec3)
    s1 = u1 - p1
    if np.linalg.norm(s1) < 1e-3 and kind not in ("zero-length-1", "zero-both", "grid"):
        u1 = p1 + np.array([1.0, 2.0, 3.0])
        s1 = u1 - p1
    lam = draw(st.floats(0.05, 3.0))
    if kind in ("parallel", "anti-parallel"):
        p2 = draw(vec3)
        u2 = p2 + (lam if kind == "parallel" else -lam) * s1
    elif kind == "collinear":
        a, b = draw(st.floats(-2.0, 3.0)), draw(st.floats(-2.0, 3.0))
        p2, u2 = p1 + a * s1, p1 + b * s1
    elif kind == "near-parallel":
        exponent = draw(st.integers(6, 12))
        n = _perpendicular(s1, draw(vec3))
        offset = draw(st.sampled_from([0.0, 1e-9, 1e-3, 1.0]))
        p2 = p1 + draw(st.floats(-1.5, 1.5)) * s1 + offset * n
        sign = draw(st.sampled_from([-1.0, 1.0]))
        u2 = p2 + sign * lam * s1 + 10.0**-exponent * np.linalg.norm(s1) * n
    elif kind == "zero-length-1":
        u1 = p1.copy()
        p2, u2 = draw(vec3), draw(vec3)
    elif kind == "zero-length-2":
        p2 = draw(vec3)
        u2 = p2.copy()
    elif kind == "zero-both":
        u1 = p1.copy()
        p2 = draw(st.one_of(vec3, st.just(p1.copy())))
        u2 = p2.copy()
    elif kind == "touching":
        p2 = p1 + draw(st.floats(0.0, 1.0)) * s1
        u2 = draw(vec3)
        if draw(st.booleans()):
            p2, u2 = u2, p2
    elif kind == "crossing":
        c, d2 = draw(vec3), draw(vec3)
        if np.linalg.norm(d2) < 1e-3:
            d2 = np.array([3.0, -1.0, 2.0])
        a, b = draw(st.floats(0.01, 1.0)), draw(st.floats(0.01, 1.0))
        p1, u1 = c - a * s1, c + (1.0 - a) * s1
        p2, u2 = c - b * d2, c + (1.0 - b) * d2
    elif kind == "grid":
        p1, u1, p2, u2 = draw(grid3), draw(grid3), draw(grid3), draw(grid3)
    else:  # tiny: the same shapes at millimetre-to-micrometre scale
        scale = 10.0 ** -draw(st.integers(3, 6))
        p1, u1 = p1 * scale, u1 * scale
        p2, u2 = draw(vec3) * scale, draw(vec3) * scale
    return kind, p1, u1, p2, u2


def with_scale(case):
    """(kind, p1, u1, p2, u2, L) of a ``degenerate_pair`` case, L = ``scale_of`` its points."""
    kind, p1, u1, p2, u2 = case
    return kind, p1, u1, p2, u2, scale_of(p1, u1, p2, u2)


def scale_of(*vs) -> float:
    """Size of the coordinates (for absolute error bounds), at least 1e-300."""
    return max(max(float(np.max(np.abs(v))) for v in vs), 1e-300)


def random_segments(rng, k, lo=-100.0, hi=100.0):
    """k random segments with end points uniform in [lo, hi]^3 (the thesis' precision set-up)."""
    return rng.uniform(lo, hi, (k, 3)), rng.uniform(lo, hi, (k, 3))
