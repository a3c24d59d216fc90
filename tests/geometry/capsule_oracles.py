"""Reference implementations for the geometry tests (plain Python / numpy, no Numba).

- :func:`exact_d2`: the exact squared segment distance in rational arithmetic (every float input
  is exactly representable as a Fraction); the minimum of the convex quadratic over the unit
  square is its interior critical point or one of the four clamped edge projections.
- :func:`alg31_d2`: Algorithm 3.1 as the thesis states it, with ``numpy.linalg.qr``: map the unit
  square through ``R x + Q^T y``, test whether the origin lies inside the parallelogram, else take
  the nearest point of its four edges, then eq. 3.9.
- :func:`ericson_d2`: Ericson's ClosestPtSegmentSegment, transcribed step by step.
- :func:`brute_d2`: dense grid search plus local refinement (an independent upper bound).
- :func:`coal_capsule_distance`: the signed capsule distance from coal (hpp-fcl).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np


def _fr(v):
    return [Fraction(float(x)) for x in v]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _clamp(x):
    return min(max(x, Fraction(0)), Fraction(1))


def exact_candidates(p1, u1, p2, u2):
    """All (d2, s, t) candidates of the exact minimisation (Fractions)."""
    P1, U1, P2, U2 = _fr(p1), _fr(u1), _fr(p2), _fr(u2)
    S1 = [U1[k] - P1[k] for k in range(3)]
    S2 = [U2[k] - P2[k] for k in range(3)]
    y = [P1[k] - P2[k] for k in range(3)]
    a, e, b = _dot(S1, S1), _dot(S2, S2), _dot(S1, S2)
    c, f = _dot(S1, y), _dot(S2, y)

    def gap(s, t):
        d = [y[k] + s * S1[k] - t * S2[k] for k in range(3)]
        return _dot(d, d)

    cands = []
    params = []
    if e > 0:
        params += [(Fraction(0), _clamp(f / e)), (Fraction(1), _clamp((f + b) / e))]
    else:
        params += [(Fraction(0), Fraction(0)), (Fraction(1), Fraction(0))]
    if a > 0:
        params += [(_clamp(-c / a), Fraction(0)), (_clamp((b - c) / a), Fraction(1))]
    else:
        params += [(Fraction(0), Fraction(0)), (Fraction(0), Fraction(1))]
    den = a * e - b * b
    if den > 0:
        s = (b * f - c * e) / den
        t = (a * f - b * c) / den
        if 0 <= s <= 1 and 0 <= t <= 1:
            params.append((s, t))
    for s, t in params:
        cands.append((gap(s, t), s, t))
    return cands


def exact_d2(p1, u1, p2, u2) -> float:
    """Exact squared distance of segments p1->u1 and p2->u2, rounded once to float."""
    return float(min(c[0] for c in exact_candidates(p1, u1, p2, u2)))


def _point_segment_2d(p, a, b):
    d = b - a
    dd = d @ d
    t = 0.0 if dd == 0.0 else min(max(((p - a) @ d) / dd, 0.0), 1.0)
    q = a + t * d
    return (q - p) @ (q - p)


def alg31_d2(p1, u1, p2, u2) -> float:
    """Alg. 3.1 with numpy's QR; only for non-degenerate (rank-2) pairs."""
    p1, u1, p2, u2 = (np.asarray(v, float) for v in (p1, u1, p2, u2))
    A = np.column_stack([u2 - p2, -(u1 - p1)])  # A = [s2, -s1], x = (lambda2, lambda1) (eq. 3.5)
    y = p2 - p1
    Q, R = np.linalg.qr(A)
    qy = Q.T @ y
    corners = [R @ np.array(x, float) + qy for x in ((0, 0), (1, 0), (1, 1), (0, 1))]
    # origin inside the convex quadrilateral: all edge cross products share a sign
    cross = [a[0] * b[1] - a[1] * b[0] for a, b in ((corners[k], corners[(k + 1) % 4]) for k in range(4))]
    if all(c >= 0 for c in cross) or all(c <= 0 for c in cross):
        umin2 = 0.0
    else:
        origin = np.zeros(2)
        umin2 = min(_point_segment_2d(origin, corners[k], corners[(k + 1) % 4]) for k in range(4))
    return max(umin2 + y @ y - qy @ qy, 0.0)  # eq. 3.9 without radii


def ericson_d2(p1, u1, p2, u2, eps=1e-200) -> float:
    """Ericson, Real-Time Collision Detection, sec. 5.1.9, in plain Python floats."""
    p1, u1, p2, u2 = (np.asarray(v, float) for v in (p1, u1, p2, u2))
    d1, d2, r = u1 - p1, u2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    clamp = lambda x: min(max(x, 0.0), 1.0)  # noqa: E731
    if a <= eps and e <= eps:
        s = t = 0.0
    elif a <= eps:
        s, t = 0.0, clamp(f / e)
    else:
        c = d1 @ r
        if e <= eps:
            t, s = 0.0, clamp(-c / a)
        else:
            b = d1 @ d2
            denom = a * e - b * b
            s = clamp((b * f - c * e) / denom) if denom != 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, clamp(-c / a)
            elif t > 1.0:
                t, s = 1.0, clamp((b - c) / a)
    g = p1 + s * d1 - (p2 + t * d2)
    return float(g @ g)


def brute_d2(p1, u1, p2, u2, n=101) -> float:
    """Grid search over (s, t) followed by alternating exact projections (an upper bound)."""
    p1, u1, p2, u2 = (np.asarray(v, float) for v in (p1, u1, p2, u2))
    S1, S2 = u1 - p1, u2 - p2
    g = np.linspace(0.0, 1.0, n)
    A = p1[None, :] + g[:, None] * S1[None, :]
    B = p2[None, :] + g[:, None] * S2[None, :]
    D = ((A[:, None, :] - B[None, :, :]) ** 2).sum(-1)
    i, j = np.unravel_index(np.argmin(D), D.shape)
    s, t = g[i], g[j]
    for _ in range(200):
        if S2 @ S2 > 0:
            t = min(max(((p1 + s * S1 - p2) @ S2) / (S2 @ S2), 0.0), 1.0)
        if S1 @ S1 > 0:
            s = min(max(((p2 + t * S2 - p1) @ S1) / (S1 @ S1), 0.0), 1.0)
    d = p1 + s * S1 - p2 - t * S2
    return float(min(D.min(), d @ d))


def coal_capsule_distance(p1, u1, r1, p2, u2, r2) -> float:
    """Signed capsule distance from coal (capsules along z, centred, posed by a transform)."""
    import coal

    def make(p, u, r):
        p, u = np.asarray(p, float), np.asarray(u, float)
        d = u - p
        length = float(np.linalg.norm(d))
        z = d / length if length > 0 else np.array([0.0, 0.0, 1.0])
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        tf = coal.Transform3s()
        tf.setRotation(R)
        tf.setTranslation(0.5 * (p + u))
        return coal.Capsule(float(r), length), tf

    c1, t1 = make(p1, u1, r1)
    c2, t2 = make(p2, u2, r2)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    return float(coal.distance(c1, t1, c2, t2, req, res))
