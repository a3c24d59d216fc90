"""The coworker as capsules in the world frame (thesis sec. 3.2, eqs. 3.17-3.22).

The thesis covers the upper body with five capsules: one upright capsule for torso and head,
whose floor position comes from the laser scanner (eq. 3.14), and upper arm and forearm of each
side, whose directions come from IMUs (eq. 3.17). This model adds the two lower legs, the part a
scanner at leg height sees. Everything is pure numpy/Numba: the MuJoCo twin
(:mod:`safecobot.sim.coworker`) and the perception of the real cell use the same functions.

Frames and conventions
----------------------
- World frame: z up, floor at z = 0, metres. ``torso_xy`` is the torso axis on the floor.
- Heading ``yaw`` [rad]: the direction the coworker faces, ``h = (cos yaw, sin yaw, 0)``;
  left is ``(-sin yaw, cos yaw, 0)``. The chest IMU frame of thesis sec. 3.2.2 is
  ``[x, y, z] = [down, left, h]``.
- Capsule order and names: :data:`CAPSULE_NAMES`. Arm capsules run proximal -> distal
  (shoulder -> elbow -> wrist, points p1, p2, p3 of eqs. 3.18-3.22), the torso bottom -> top,
  the legs ankle -> knee.
- Arm angles, per side (rows left, right), [rad]: flexion (arm raised forwards), abduction (raised
  sideways, outwards positive), elbow flexion (0 = straight) and humeral rotation (turns the
  plane in which the elbow bends). All zero: arms hanging straight down. See :func:`arm_directions`.
- Leg swing [rad] per side: rotation of the straight leg about the hip's lateral axis, forwards
  positive.

Torso capsule: radius ``torso_radius`` (half chest breadth, which also covers head radius and
half chest depth for every tabulated body); its bottom tip at the hip (trochanterion) height and
its top tip at the stature. Leg capsules: radius ``calf_radius``, axis from the ankle
(lateral malleolus height) to the knee (tibial height) along the straight leg.

Not a certified safety function: the model is as good as its dimensions and sensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import as_float_array, finite_array
from .._kernel_call import FLOAT, INT, OUT1, OUT2, OUT3, VEC, Kernel
from ..errors import InputShapeError, InputTypeError, JointLimitError, NonFiniteError
from . import _human_kernels as _k
from .anthropometry import BodyDimensions

_ARM_FRAMES = Kernel(_k.arm_frames, FLOAT, VEC, INT, OUT2, OUT2)  # yaw, angles (4,), side, U, F (3, 3)
# geometry, torso x, y, yaw, directions (2, 2, 3), leg swings (2,), start, end (7, 3)
_PLACE = Kernel(_k.place_capsules, OUT1, FLOAT, FLOAT, FLOAT, OUT3, OUT1, OUT2, OUT2)
# geometry, torso x, y, yaw, arm angles (2, 4), leg swings, start, end (7, 3), frames (7, 3, 3), directions (2, 2, 3)
_POSE = Kernel(_k.pose_from_angles, OUT1, FLOAT, FLOAT, FLOAT, OUT2, OUT1, OUT2, OUT2, OUT3, OUT3)

CAPSULE_NAMES = ("torso", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right", "leg_left", "leg_right")
N_CAPSULES = len(CAPSULE_NAMES)

#: Allowed arm angles [rad], rows flexion, abduction, elbow, humeral rotation; columns (min, max).
#: Roughly the active ranges of motion of an adult (a simple model, not clinical data).
ARM_ANGLE_RANGES = np.array(
    [
        [np.deg2rad(-60.0), np.deg2rad(180.0)],
        [np.deg2rad(-30.0), np.deg2rad(90.0)],
        [0.0, np.deg2rad(150.0)],
        [np.deg2rad(-90.0), np.deg2rad(90.0)],
    ]
)
ARM_ANGLE_RANGES.setflags(write=False)
#: Largest leg swing allowed [rad] (either direction).
MAX_LEG_SWING = np.deg2rad(60.0)


@dataclass(frozen=True)
class HumanCapsules:
    """Capsules of one coworker pose, world frame, metres.

    Attributes
    ----------
    names : tuple of str
        :data:`CAPSULE_NAMES`.
    start, end : ndarray, shape (7, 3)
        Axis end points.
    radius : ndarray, shape (7,)
    frames : ndarray, shape (7, 3, 3) or None
        Segment frames (world from segment, z along start -> end) where the pose fixes them
        (poses given by angles); None for poses given by directions only.
    """

    names: tuple[str, ...]
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    frames: np.ndarray | None = None


def pack_geometry(dims: BodyDimensions) -> np.ndarray:
    """The numbers of the capsule model as one float64 vector (layout ``G_*`` in the kernels)."""
    if not isinstance(dims, BodyDimensions):
        raise InputTypeError(f"dims must be a BodyDimensions, got {type(dims).__name__}")
    g = np.empty(_k.GEOMETRY_LEN)
    g[_k.G_TORSO_R] = dims.torso_radius
    g[_k.G_TORSO_BOTTOM] = dims.trochanterion_height + dims.torso_radius
    g[_k.G_TORSO_TOP] = dims.stature - dims.torso_radius
    g[_k.G_CHEST] = dims.chest_height
    g[_k.G_D1], g[_k.G_D2], g[_k.G_D3], g[_k.G_D4] = dims.d1, dims.d2, dims.d3, dims.d4
    g[_k.G_HIP_Z] = dims.trochanterion_height
    g[_k.G_LEG_OFFSET] = 0.5 * dims.leg_spacing
    g[_k.G_KNEE] = dims.trochanterion_height - dims.tibial_height
    g[_k.G_ANKLE] = dims.leg_length
    return g


def capsule_radii(dims: BodyDimensions) -> np.ndarray:
    """Radii (7,) [m] in :data:`CAPSULE_NAMES` order."""
    ua, fa = dims.upper_arm_radius, dims.forearm_radius
    return np.array([dims.torso_radius, ua, fa, ua, fa, dims.calf_radius, dims.calf_radius])


def _scalar(x, name: str) -> float:
    a = as_float_array(x, name)
    if a.shape != ():
        raise InputShapeError(f"{name} must be a scalar, got shape {a.shape}")
    if not np.isfinite(a):
        raise NonFiniteError(f"{name} must be finite, got {float(a)}")
    return float(a)


def _legs(leg_swing) -> np.ndarray:
    legs = finite_array(leg_swing, (2,), "leg_swing")
    if np.any(np.abs(legs) > MAX_LEG_SWING):
        raise JointLimitError(f"leg_swing must lie within +-{MAX_LEG_SWING:.4f} rad, got {legs.tolist()}")
    return legs


def check_arm_angles(arm_angles) -> np.ndarray:
    """Validate arm angles (2, 4) [rad] against :data:`ARM_ANGLE_RANGES`; returns a float64 copy.

    Raises
    ------
    InputShapeError, NonFiniteError
        Wrong shape, NaN or infinity.
    JointLimitError
        An angle outside its range (the message names side and angle).
    """
    a = np.array(finite_array(arm_angles, (2, 4), "arm_angles"))
    lo, hi = ARM_ANGLE_RANGES[:, 0], ARM_ANGLE_RANGES[:, 1]
    bad = (a < lo - 1e-12) | (a > hi + 1e-12)
    if bad.any():
        k, j = map(int, np.argwhere(bad)[0])
        what = ("flexion", "abduction", "elbow", "humeral rotation")[j]
        raise JointLimitError(
            f"{('left', 'right')[k]} arm {what} = {a[k, j]:.4f} rad lies outside [{lo[j]:.4f}, {hi[j]:.4f}] rad"
        )
    return a


def arm_directions(yaw, arm_angles) -> np.ndarray:
    """Unit directions of upper arms and forearms (2, 2, 3) in the world from arm angles.

    Parameters
    ----------
    yaw : float
        Heading [rad].
    arm_angles : array_like, shape (2, 4)
        Rows left, right; columns flexion, abduction, elbow, humeral rotation [rad]
        (:data:`ARM_ANGLE_RANGES`).

    Returns
    -------
    ndarray, shape (2, 2, 3)
        ``[side, 0]`` upper arm (shoulder -> elbow, thesis v2 / d3), ``[side, 1]`` forearm
        (elbow -> wrist, v3 / d4). In the body frame (x heading, y left, z up) the upper arm is
        ``(sin fl cos ab, s sin ab, -cos fl cos ab)``, s = +1 left and -1 right.
    """
    yaw = _scalar(yaw, "yaw")
    a = check_arm_angles(arm_angles)
    U, F = np.empty((3, 3)), np.empty((3, 3))
    out = np.empty((2, 2, 3))
    for k in range(2):
        _ARM_FRAMES.entry(yaw, a[k], k, U, F)
        out[k, 0], out[k, 1] = U[:, 2], F[:, 2]
    return out


def arm_directions_from_imus(quaternions_wxyz) -> np.ndarray:
    """Arm directions (2, 2, 3) from IMU orientations in the world frame (thesis eq. 3.17).

    Each arm IMU has its x axis along its segment (sec. 3.2.2), so the segment direction is the
    rotated ``[1, 0, 0]``: ``v_i^b = w v_i^imu w^-1`` divided by the segment length.

    Parameters
    ----------
    quaternions_wxyz : array_like, shape (2, 2, 4)
        ``[side, segment]`` unit quaternions (w, x, y, z) of the upper-arm and forearm IMUs,
        already calibrated into the world / robot base frame (eq. 3.16). They are normalised.
    """
    q = finite_array(quaternions_wxyz, (2, 2, 4), "quaternions_wxyz")
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n < 1e-9):
        raise NonFiniteError("quaternions_wxyz holds a zero quaternion")
    w, x, y, z = np.moveaxis(q / n, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)


def human_capsules(dims: BodyDimensions, torso_xy, yaw, arm_dirs, leg_swing=(0.0, 0.0)) -> HumanCapsules:
    """Capsules of the coworker from torso position, heading and arm directions (eqs. 3.18-3.22).

    Parameters
    ----------
    dims : BodyDimensions
    torso_xy : array_like, shape (2,)
        Torso axis on the floor, world frame [m] (from the scanner: eq. 3.14 plus 3.20).
    yaw : float
        Heading [rad]; places the shoulders (chest IMU frame, v1) and the legs.
    arm_dirs : array_like, shape (2, 2, 3)
        ``[side, segment]`` directions of upper arm and forearm, world frame (e.g. from
        :func:`arm_directions_from_imus`); non-zero vectors, normalised here.
    leg_swing : array_like, shape (2,)
        Leg swings [rad], left and right, within +-:data:`MAX_LEG_SWING`.

    Returns
    -------
    HumanCapsules
        ``frames`` is None (directions do not fix the roll of a segment).

    Raises
    ------
    InputShapeError, NonFiniteError, JointLimitError
    """
    g = pack_geometry(dims)
    xy = finite_array(torso_xy, (2,), "torso_xy")
    yaw = _scalar(yaw, "yaw")
    d = finite_array(arm_dirs, (2, 2, 3), "arm_dirs")
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(n < 1e-9):
        raise NonFiniteError("arm_dirs holds a zero vector; directions must be non-zero")
    d = np.ascontiguousarray(d / n)
    start, end = np.empty((N_CAPSULES, 3)), np.empty((N_CAPSULES, 3))
    _PLACE.entry(g, xy[0], xy[1], yaw, d, _legs(leg_swing), start, end)
    return HumanCapsules(CAPSULE_NAMES, start, end, capsule_radii(dims))


def human_capsules_from_angles(dims: BodyDimensions, torso_xy, yaw, arm_angles, leg_swing=(0.0, 0.0)) -> HumanCapsules:
    """Capsules and segment frames of the coworker from arm angles (see :func:`arm_directions`).

    Same as :func:`human_capsules` with ``arm_dirs = arm_directions(yaw, arm_angles)``; in
    addition ``frames`` (7, 3, 3) holds each segment's frame: torso ``[heading, left, up]``,
    upper arm ``[n0, u x n0, u]``, forearm ``[., elbow axis, f]``, legs ``[forward normal, left,
    ankle -> knee]``.
    """
    g = pack_geometry(dims)
    xy = finite_array(torso_xy, (2,), "torso_xy")
    yaw = _scalar(yaw, "yaw")
    a = check_arm_angles(arm_angles)
    start, end = np.empty((N_CAPSULES, 3)), np.empty((N_CAPSULES, 3))
    frames, dirs = np.empty((N_CAPSULES, 3, 3)), np.empty((2, 2, 3))
    _POSE.entry(g, xy[0], xy[1], yaw, a, _legs(leg_swing), start, end, frames, dirs)
    return HumanCapsules(CAPSULE_NAMES, start, end, capsule_radii(dims), frames)


__all__ = [
    "HumanCapsules",
    "human_capsules",
    "human_capsules_from_angles",
    "arm_directions",
    "arm_directions_from_imus",
    "check_arm_angles",
    "capsule_radii",
    "pack_geometry",
    "CAPSULE_NAMES",
    "N_CAPSULES",
    "ARM_ANGLE_RANGES",
    "MAX_LEG_SWING",
]
