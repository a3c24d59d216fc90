"""Immutable robot model: modified DH kinematics, link inertias, limits, tool and body capsules.

Conventions (docs/robots.md): modified DH (Craig), ``A_i = RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i)``,
all joints revolute, base z up, SI units. Link i's centre of mass ``com[i-1]`` and its inertia
about the COM ``inertia[i-1]`` are expressed in frame i. Public link numbers run 1..n.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from .._checks import as_float_array
from ..errors import InputShapeError, InputTypeError, JointLimitError, ModelError, NonFiniteError
from . import _layout as L
from .inertia import check_inertia

#: Largest number of joints a model may have (kernels are O(n^3) at worst).
MAX_JOINTS = 256

_GRAVITY = (0.0, 0.0, -9.81)


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr = np.ascontiguousarray(arr, dtype=np.float64).copy()
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class Capsule:
    """A capsule rigidly attached to one link: the axis segment ``start -> end`` plus ``radius``.

    Attributes
    ----------
    link : int
        Link number 1..n the capsule moves with (0 = the fixed base).
    start, end : ndarray, shape (3,)
        Axis end points in frame ``link`` [m].
    radius : float
        Capsule radius [m], > 0.
    name : str
        Human-readable label.
    """

    link: int
    start: np.ndarray
    end: np.ndarray
    radius: float
    name: str = ""

    def __post_init__(self) -> None:
        for attr in ("start", "end"):
            v = as_float_array(getattr(self, attr), f"capsule {attr}")
            if v.shape != (3,):
                raise InputShapeError(f"capsule {attr} must have shape (3,), got {v.shape}")
            if not np.isfinite(v).all():
                raise NonFiniteError(f"capsule {attr} holds NaN or infinity")
            object.__setattr__(self, attr, _frozen(v))
        r = float(self.radius)
        if not np.isfinite(r) or r <= 0.0:
            raise ModelError(f"capsule radius must be finite and > 0, got {self.radius}")
        object.__setattr__(self, "radius", r)
        if int(self.link) != self.link or self.link < 0:
            raise ModelError(f"capsule link must be an integer >= 0, got {self.link}")
        object.__setattr__(self, "link", int(self.link))


#: The array fields of a RobotModel, converted, validated and frozen when it is built.
_ARRAY_FIELDS = (
    "alpha",
    "a",
    "d",
    "mass",
    "com",
    "inertia",
    "q_min",
    "q_max",
    "qd_max",
    "tau_max",
    "flange",
    "tool",
    "gravity",
)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Serial chain of n revolute joints; immutable (arrays are read-only).

    Attributes
    ----------
    name : str
    alpha, a, d : ndarray, shape (n,)
        Modified DH parameters [rad, m, m].
    mass : ndarray, shape (n,)
        Link masses [kg], > 0.
    com : ndarray, shape (n, 3)
        Centre of mass of link i in frame i [m].
    inertia : ndarray, shape (n, 3, 3)
        Inertia of link i about its COM, in frame i [kg m^2].
    q_min, q_max : ndarray, shape (n,)
        Joint position limits [rad].
    qd_max : ndarray, shape (n,)
        Joint speed limits (symmetric) [rad/s].
    tau_max : ndarray, shape (n,)
        Joint torque limits (symmetric) [N m].
    flange : ndarray, shape (4, 4)
        Frame n -> mechanical flange (e.g. a media flange's height) [m].
    tool : ndarray, shape (4, 4)
        Flange -> tool centre point (TCP).
    capsules : tuple of Capsule
        Capsules covering the robot body, for distance computations.
    gravity : ndarray, shape (3,)
        Gravitational acceleration in the base frame [m/s^2].
    """

    name: str
    alpha: np.ndarray
    a: np.ndarray
    d: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    tau_max: np.ndarray
    flange: np.ndarray
    tool: np.ndarray
    capsules: tuple[Capsule, ...] = ()
    gravity: np.ndarray = field(default_factory=lambda: np.array(_GRAVITY))
    #: (n, COLS) per-link constants read by the Numba kernels (see ``_layout``).
    packed: np.ndarray = field(init=False, repr=False)
    #: (4, 4) frame n -> TCP, i.e. ``flange @ tool``.
    tcp_offset: np.ndarray = field(init=False, repr=False)
    #: (3,) TCP position in frame n (the translation of ``tcp_offset``).
    tcp_point: np.ndarray = field(init=False, repr=False)
    #: (k, 8) the capsules for kernels: link number, start (3), end (3) in the link frame [m], radius [m].
    capsule_pack: np.ndarray = field(init=False, repr=False)
    #: Number of joints.
    n: int = field(init=False)

    # ------------------------------------------------------------------ construction
    def __post_init__(self) -> None:
        n = _validate_chain(self)
        object.__setattr__(self, "n", n)
        for name in _ARRAY_FIELDS:
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "packed", _frozen(_pack(self)))
        self._set_tool(self.tool, self.capsules)

    def _set_tool(self, tool: np.ndarray, capsules: Iterable[Capsule]) -> None:
        """Set the tool (checked (4, 4) transform), the capsules and what is derived from them."""
        caps = tuple(capsules)
        for c in caps:
            if not isinstance(c, Capsule):
                raise InputTypeError(f"capsules must be Capsule instances, got {type(c).__name__}")
            if c.link > self.n:
                raise ModelError(f"capsule {c.name!r} is attached to link {c.link}, but the model has {self.n} links")
        object.__setattr__(self, "tool", _frozen(tool))
        object.__setattr__(self, "capsules", caps)
        object.__setattr__(
            self,
            "capsule_pack",
            _frozen(np.array([[c.link, *c.start, *c.end, c.radius] for c in caps], dtype=float).reshape(len(caps), 8)),
        )
        object.__setattr__(self, "tcp_offset", _frozen(self.flange @ self.tool))
        object.__setattr__(self, "tcp_point", _frozen(self.tcp_offset[:3, 3]))

    @classmethod
    def from_dh(
        cls,
        alpha,
        a,
        d,
        mass,
        com,
        inertia,
        *,
        q_min=None,
        q_max=None,
        qd_max=None,
        tau_max=None,
        flange=None,
        tool=None,
        capsules: Iterable[Capsule] | None = None,
        gravity=_GRAVITY,
        name: str = "custom",
        capsule_radius: float = 0.05,
    ) -> RobotModel:
        """Build a model from modified DH parameters and link inertial data.

        Parameters
        ----------
        alpha, a, d : array_like, shape (n,)
            Modified DH parameters [rad, m, m].
        mass : array_like, shape (n,)
            Link masses [kg].
        com : array_like, shape (n, 3)
            COM of link i in frame i [m].
        inertia : array_like, shape (n, 3, 3)
            Inertia of link i about its COM in frame i [kg m^2].
        q_min, q_max : array_like, shape (n,), optional
            Position limits [rad]; default -pi..pi (generic: set your robot's real limits).
        qd_max, tau_max : array_like, shape (n,), optional
            Speed [rad/s] and torque [N m] limits; default 3 rad/s and 1000 N m.
        flange, tool : array_like, shape (4, 4), optional
            Frame n -> flange and flange -> TCP; default identity.
        capsules : iterable of Capsule, optional
            Body capsules; default one capsule of ``capsule_radius`` per link along the link's
            DH segment (see :func:`link_segment_capsules`).
        gravity : array_like, shape (3,)
            Gravity in the base frame [m/s^2].
        """
        alpha = as_float_array(alpha, "alpha")
        n = alpha.shape[0] if alpha.ndim == 1 else -1
        if n < 1:
            raise InputShapeError(f"alpha must be a 1-D array of n >= 1 joints, got shape {alpha.shape}")

        def default(x, value):
            return np.full(n, value) if x is None else x

        model = cls(
            name=name,
            alpha=alpha,
            a=as_float_array(a, "a"),
            d=as_float_array(d, "d"),
            mass=as_float_array(mass, "mass"),
            com=as_float_array(com, "com"),
            inertia=as_float_array(inertia, "inertia"),
            q_min=as_float_array(default(q_min, -np.pi), "q_min"),
            q_max=as_float_array(default(q_max, np.pi), "q_max"),
            qd_max=as_float_array(default(qd_max, 3.0), "qd_max"),
            tau_max=as_float_array(default(tau_max, 1000.0), "tau_max"),
            flange=np.eye(4) if flange is None else as_float_array(flange, "flange"),
            tool=np.eye(4) if tool is None else as_float_array(tool, "tool"),
            capsules=(),
            gravity=as_float_array(gravity, "gravity"),
        )
        caps = link_segment_capsules(model, capsule_radius) if capsules is None else tuple(capsules)
        return replace(model, capsules=caps)

    def __repr__(self) -> str:
        return f"RobotModel(name={self.name!r}, n={self.n}, capsules={len(self.capsules)})"

    # ------------------------------------------------------------------ derived models
    def with_tool(self, tool, capsules: Iterable[Capsule] | None = None) -> RobotModel:
        """A copy with another flange -> TCP transform (4, 4).

        Without ``capsules``, capsules on link n that ended at the old TCP are stretched to end at
        the new TCP (so the wrist capsule keeps covering the tool); others are kept as they are.
        """
        tool = _checked_transform(as_float_array(tool, "tool"), "tool")
        if capsules is None:
            old_tip = self.tcp_offset[:3, 3]
            new_tip = (self.flange @ tool)[:3, 3]
            capsules = tuple(
                replace(c, end=new_tip.copy()) if c.link == self.n and np.allclose(c.end, old_tip, atol=1e-12) else c
                for c in self.capsules
            )
        # Only the tool and the capsules change: copy the validated chain instead of validating it again
        # (0.6 ms: a flange model derived inside a 1 kHz loop would cost most of a cycle).
        out = copy.copy(self)
        out._set_tool(tool, capsules)
        return out

    def with_payload(self, mass: float, com, inertia) -> RobotModel:
        """A copy whose last link carries a rigid payload.

        Parameters
        ----------
        mass : float
            Payload mass [kg], >= 0.
        com : array_like, shape (3,)
            Payload COM in the TCP frame [m].
        inertia : array_like, shape (3, 3)
            Payload inertia about its own COM, TCP frame axes [kg m^2].
        """
        mass = float(mass)
        if not np.isfinite(mass) or mass < 0.0:
            raise ModelError(f"payload mass must be finite and >= 0, got {mass}")
        com = as_float_array(com, "payload com")
        inertia = as_float_array(inertia, "payload inertia")
        if com.shape != (3,) or inertia.shape != (3, 3):
            raise InputShapeError(f"payload com must be (3,) and inertia (3, 3), got {com.shape}, {inertia.shape}")
        if mass == 0.0:
            return self
        check_inertia(inertia, self.n)
        R, p = self.tcp_offset[:3, :3], self.tcp_offset[:3, 3]
        c_pay = R @ com + p  # payload COM in frame n
        i_pay = R @ inertia @ R.T
        m0, c0, i0 = self.mass[-1], self.com[-1], self.inertia[-1]
        m_tot = m0 + mass
        c_tot = (m0 * c0 + mass * c_pay) / m_tot

        def shift(m, c):  # parallel-axis term moving an inertia from COM c to c_tot
            r = c - c_tot
            return m * (r @ r * np.eye(3) - np.outer(r, r))

        i_tot = i0 + shift(m0, c0) + i_pay + shift(mass, c_pay)
        i_tot = 0.5 * (i_tot + i_tot.T)
        check_inertia(i_tot, self.n)
        masses, coms, inertias = self.mass.copy(), self.com.copy(), self.inertia.copy()
        masses[-1], coms[-1], inertias[-1] = m_tot, c_tot, i_tot
        # Only the last link changed: copy the validated model and repack that row (and the masses
        # beyond each link) instead of validating the whole chain again (re-planning calls this per box).
        P = self.packed.copy()
        _pack_inertials(P, self.n - 1, m_tot, c_tot, i_tot)
        _pack_sigma(P, masses)
        out = copy.copy(self)
        for name, value in (("mass", masses), ("com", coms), ("inertia", inertias), ("packed", P)):
            object.__setattr__(out, name, _frozen(value))
        return out

    # ------------------------------------------------------------------ limits
    def check_limits(self, q=None, qd=None, tau=None, *, what: str = "", consequence: str = "") -> None:
        """Raise :class:`JointLimitError` if any given vector lies outside the model's limits.

        The one joint-limit check of the package: the twin, the KST client and controller and
        the scenarios all call it. ``q`` must lie in ``[q_min, q_max]`` [rad], ``|qd|`` within
        ``qd_max`` [rad/s] and ``|tau|`` within ``tau_max`` [N m]; the first joint (1-based) that
        does not is named. ``what`` (e.g. ``"move_joints"``) starts the message and
        ``consequence`` (e.g. ``"nothing was sent"``) ends it.
        """
        from .._checks import finite_joint_vector

        head = f"{what}: " if what else ""
        tail = f"; {consequence}" if consequence else ""
        if q is not None:
            q = finite_joint_vector(q, self.n, "q")
            bad = np.flatnonzero((q < self.q_min) | (q > self.q_max))
            if bad.size:
                j = bad[0]
                raise JointLimitError(
                    f"{head}joint {j + 1} position {q[j]:.6g} rad is outside "
                    f"[{self.q_min[j]:.6g}, {self.q_max[j]:.6g}]{tail}"
                )
        for vec, lim, name, unit in ((qd, self.qd_max, "velocity", "rad/s"), (tau, self.tau_max, "torque", "N m")):
            if vec is None:
                continue
            vec = finite_joint_vector(vec, self.n, name)
            bad = np.flatnonzero(np.abs(vec) > lim)
            if bad.size:
                j = bad[0]
                raise JointLimitError(
                    f"{head}joint {j + 1} {name} {vec[j]:.6g} {unit} exceeds the limit +-{lim[j]:.6g}{tail}"
                )


# ---------------------------------------------------------------------- helpers
def link_segment_capsules(model: RobotModel, radius: float) -> tuple[Capsule, ...]:
    """One capsule per link from its frame origin to the next frame's origin (the TCP for link n).

    The next origin in frame i is the translation of ``A_{i+1}``, ``(a, -sin(alpha) d, cos(alpha) d)``,
    which does not depend on q. Links whose segment is shorter than 1 mm get no capsule.
    """
    caps = []
    for i in range(model.n):
        if i + 1 < model.n:
            al, aa, dd = model.alpha[i + 1], model.a[i + 1], model.d[i + 1]
            end = np.array([aa, -np.sin(al) * dd, np.cos(al) * dd])
        else:
            end = model.tcp_offset[:3, 3].copy()
        if np.linalg.norm(end) >= 1e-3:
            caps.append(Capsule(i + 1, np.zeros(3), end, radius, f"link{i + 1}"))
    return tuple(caps)


def _validate_chain(m: RobotModel) -> int:
    """Check shapes, finiteness and physical validity of every field; return n."""
    arrays = {k: as_float_array(getattr(m, k), k) for k in _ARRAY_FIELDS}
    if arrays["alpha"].ndim != 1 or arrays["alpha"].shape[0] < 1:
        raise InputShapeError(f"alpha must be a 1-D array of n >= 1 joints, got shape {arrays['alpha'].shape}")
    n = arrays["alpha"].shape[0]
    if n > MAX_JOINTS:
        raise ModelError(f"at most {MAX_JOINTS} joints are supported, got {n}")
    want = {
        "alpha": (n,),
        "a": (n,),
        "d": (n,),
        "mass": (n,),
        "com": (n, 3),
        "inertia": (n, 3, 3),
        "q_min": (n,),
        "q_max": (n,),
        "qd_max": (n,),
        "tau_max": (n,),
        "flange": (4, 4),
        "tool": (4, 4),
        "gravity": (3,),
    }
    for k, shape in want.items():
        if arrays[k].shape != shape:
            raise InputShapeError(f"{k} must have shape {shape} for an {n}-joint chain, got {arrays[k].shape}")
        if not np.isfinite(arrays[k]).all():
            raise NonFiniteError(f"{k} holds NaN or infinity")
    if (arrays["mass"] <= 0.0).any():
        j = int(np.flatnonzero(arrays["mass"] <= 0.0)[0])
        raise ModelError(f"link {j + 1} mass must be > 0 kg, got {arrays['mass'][j]}")
    for i in range(n):
        check_inertia(arrays["inertia"][i], i + 1)
    if (arrays["q_min"] >= arrays["q_max"]).any():
        j = int(np.flatnonzero(arrays["q_min"] >= arrays["q_max"])[0])
        raise ModelError(f"joint {j + 1}: q_min {arrays['q_min'][j]} must be < q_max {arrays['q_max'][j]}")
    for k in ("qd_max", "tau_max"):
        if (arrays[k] <= 0.0).any():
            j = int(np.flatnonzero(arrays[k] <= 0.0)[0])
            raise ModelError(f"joint {j + 1}: {k} must be > 0, got {arrays[k][j]}")
    for k in ("flange", "tool"):
        _checked_transform(arrays[k], k)
    return n


def _checked_transform(T: np.ndarray, name: str) -> np.ndarray:
    """``T`` if it is a finite (4, 4) homogeneous transform (orthonormal rotation, last row 0 0 0 1)."""
    if T.shape != (4, 4):
        raise InputShapeError(f"{name} must have shape (4, 4), got {T.shape}")
    if not np.isfinite(T).all():
        raise NonFiniteError(f"{name} holds NaN or infinity")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0 or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ModelError(f"{name} must be a homogeneous transform (orthonormal rotation, last row 0 0 0 1)")
    return T


_SYM6 = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _pack(m: RobotModel) -> np.ndarray:
    """Per-link constants for the kernels, in the column layout of ``_layout``."""
    n = m.n
    P = np.zeros((n, L.COLS))
    P[:, L.ALPHA], P[:, L.A], P[:, L.D] = m.alpha, m.a, m.d
    P[:, L.CA], P[:, L.SA] = np.cos(m.alpha), np.sin(m.alpha)
    for i in range(n):
        _pack_inertials(P, i, m.mass[i], m.com[i], m.inertia[i])
    _pack_sigma(P, m.mass)
    return P


def _pack_sigma(P: np.ndarray, mass: np.ndarray) -> None:
    """Column SIGMA: the mass beyond each link, sum_{k > i} m_k [kg]."""
    P[:, L.SIGMA] = np.concatenate([np.cumsum(mass[::-1])[::-1][1:], [0.0]])


def _pack_inertials(P: np.ndarray, i: int, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    """Row i's inertial columns: mass, COM, inertia about the COM and the frame origin, m c, and the
    factorisation of the inertia (smallest principal moment, Q) that the kernels read."""
    P[i, L.MASS] = mass
    P[i, L.CX : L.CZ + 1] = com
    about_origin = inertia + mass * (com @ com * np.eye(3) - np.outer(com, com))
    for k, (r, c) in enumerate(_SYM6):
        P[i, L.IXX + k] = inertia[r, c]
        P[i, L.OXX + k] = about_origin[r, c]
    P[i, L.MCX : L.MCZ + 1] = mass * com
    lam, vec = np.linalg.eigh(0.5 * (inertia + inertia.T))
    P[i, L.LMIN] = lam[0]
    Q = vec[:, 1:] * np.sqrt(np.maximum(lam[1:] - lam[0], 0.0))
    P[i, L.Q00 : L.Q21 + 1] = Q.ravel()
