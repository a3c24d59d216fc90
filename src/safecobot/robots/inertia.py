"""Validation and repair of rigid-body inertia tensors.

A physically realisable inertia tensor about the centre of mass is symmetric, positive definite
and its principal moments satisfy the triangle inequality ``l1 + l2 >= l3``.
"""

from __future__ import annotations

import numpy as np

from ..errors import InertiaError

#: Relative tolerance on the triangle inequality and symmetry (published data carry 3-4 digits).
TRIANGLE_RTOL = 1e-9


def principal_moments(inertia: np.ndarray) -> np.ndarray:
    """Principal moments (ascending) of a symmetric 3x3 tensor [kg m^2]."""
    return np.linalg.eigvalsh(0.5 * (inertia + inertia.T))


def check_inertia(inertia: np.ndarray, link: int) -> None:
    """Raise :class:`InertiaError` unless ``inertia`` (3, 3) is a valid tensor about the COM.

    ``link`` is the 1-based link number, used only in the message.
    """
    if inertia.shape != (3, 3):
        raise InertiaError(f"link {link}: inertia must be 3x3, got {inertia.shape}")
    if not np.isfinite(inertia).all():
        raise InertiaError(f"link {link}: inertia holds NaN or infinity")
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > TRIANGLE_RTOL * scale:
        raise InertiaError(f"link {link}: inertia is not symmetric:\n{inertia}")
    lam = principal_moments(inertia)
    if lam[0] <= 0.0:
        raise InertiaError(f"link {link}: inertia is not positive definite (principal moments {lam.tolist()})")
    if lam[0] + lam[1] < lam[2] * (1.0 - TRIANGLE_RTOL):
        raise InertiaError(
            f"link {link}: principal moments {lam.tolist()} violate the triangle inequality "
            f"l1 + l2 >= l3 (no rigid body has this inertia); repair_triangle() gives the nearest "
            "trace-preserving tensor that satisfies it"
        )


def repair_triangle(inertia: np.ndarray, margin: float = 1e-6) -> np.ndarray:
    """Nearest trace-preserving tensor with the same principal axes that meets the triangle inequality.

    With the excess ``delta = l3 - l1 - l2 > 0`` the two smaller moments grow by ``x`` and the
    largest shrinks by ``2x``, ``x = (delta + margin * l3) / 4``: the trace and the principal axes
    are kept and the tensor lands just inside the boundary (``l1 + l2 - l3 ~ margin * l3``), so
    that rounding cannot push it back out (physics engines such as MuJoCo check this too).
    Tensors that already satisfy it are returned unchanged.
    """
    sym = 0.5 * (inertia + inertia.T)
    lam, vec = np.linalg.eigh(sym)
    delta = lam[2] - lam[0] - lam[1]
    if delta <= 0.0:
        return sym
    x = 0.25 * (delta + margin * lam[2])
    lam = lam + np.array([x, x, -2.0 * x])
    return (vec * lam) @ vec.T


def random_inertia(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """A random valid inertia tensor: random principal axes, moments meeting the triangle inequality.

    Moments are drawn as ``l_i = scale * (s_j + s_k)`` from positive ``s`` (the second moments of a
    mass distribution), which satisfies the triangle inequality by construction.
    """
    s = rng.uniform(0.05, 1.0, 3) * scale
    lam = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    # Random rotation from a random unit quaternion (w, x, y, z).
    quat = rng.normal(size=4)
    w, x, y, z = quat / np.linalg.norm(quat)
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    out = (rot * lam) @ rot.T
    return 0.5 * (out + out.T)
