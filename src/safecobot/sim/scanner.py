"""Simulated 2-D laser scanner standing in for a SICK TiM5xx at leg height (thesis sec. 3.2.1).

The scanner casts one horizontal fan of rays per scan against everything in the cell except the
robot (floor, table, obstacles, the coworker's geoms), adds the device's range noise, and reports 0
where there is no echo, as the real device does. The fan is cast by a Numba kernel
(:mod:`._ray_fan`) that culls geoms by their silhouette before calling MuJoCo's ``mju_rayGeom``, so
the readings equal ``mujoco.mj_multiRay``'s at a tenth to a twentieth of its cost; models with visible
meshes, height fields or SDFs (which that kernel does not cast) use ``mj_multiRay`` itself.

Scanner frame: origin at the scanner's optical centre, z up (the scan plane is horizontal), x the
middle beam. Beam angles theta run counter-clockwise seen from above from -135 deg to +135 deg
(the ROS convention; SICK's own angles are these plus 90 deg, i.e. -45 ... 225 deg). A reading r at
angle theta is the point ``r (cos theta, sin theta)`` in the scanner frame (thesis eq. 3.13 without
the leg radius).

Not modelled: the sweep time within one scan (all beams are cast at one instant), beam divergence
and mixed pixels at edges, remission (dark clothing, shiny surfaces) other than a random dropout,
multiple echoes, the ±60 mm systematic error (a constant ``range_bias`` may stand in for it),
temperature drift, and the millimetre quantisation of the telegram (the CoLa encoder rounds).
Geoms with alpha 0 in their ``rgba`` are invisible to MuJoCo's ray casts and therefore to this
scanner. The TiM5xx is a measuring device, not a safety-rated sensor; neither is this model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import types

from .._kernel_call import FLOAT, GEOM_TYPE, OK, OUT1, Kernel, raise_for_status
from ..errors import ConfigurationError, InputTypeError, InputValueError
from ._ray_fan import RayFan, fan_castable
from ._sensor_math import NormalBlocks, SampleClock, Scheduled, measured_ranges
from .mjcf import CellLayout, MjcfPart

_RO_VEC = types.Array(types.float64, 1, "A", readonly=True)
#: measured_ranges through the entry point of its one signature (a dispatcher resolves 9 arguments per scan).
_MEASURED_RANGES = Kernel(
    measured_ranges,
    OUT1,  # true ranges
    types.Array(types.int32, 1, "C"),  # geom ids
    _RO_VEC,  # unit noise (a row of a NormalBlocks block, or zeros)
    FLOAT,
    FLOAT,
    FLOAT,
    FLOAT,  # sigma, bias, range_min, range_max
    types.Array(types.boolean, 1, "C"),  # dropouts
    OUT1,
)

#: Beam counts of the TiM5xx family over 270 deg: TiM551 (1 deg), TiM561/571 (0.3333 deg).
BEAM_COUNTS = (271, 811)
FIELD_OF_VIEW = math.radians(270.0)


@dataclass(frozen=True)
class ScannerConfig:
    """Mounting and device parameters of the simulated scanner.

    Attributes
    ----------
    position : tuple of float
        Optical centre in the world frame [m] (default: 3 cm outside the (+x, +y) corner of the
        default table, 0.30 m above the floor, i.e. at calf height).
    yaw : float
        Heading of the scanner x axis (middle beam) about the world z axis [rad]; default pi/4,
        looking diagonally away from the table so that the 90 deg blind sector faces it.
    n_beams : int
        271 (1 deg, TiM551) or 811 (0.3333 deg, TiM561/571).
    rate : float
        Scan frequency [Hz] (15 Hz on the TiM5xx).
    range_min, range_max : float
        Working range [m]; echoes outside it read 0. 0.05 m and 8 m (TiM551 at 10 % remission;
        the device nominally reaches 10 m, the TiM571 25 m).
    range_noise_std : float
        Standard deviation of the Gaussian range noise [m] (datasheet: 20 mm, 1 sigma).
    range_bias : float
        Constant range offset added to every echo [m] (the datasheet's systematic error is up to
        ±60 mm; default 0).
    dropout : float
        Probability in [0, 1) that a beam that hit something returns no echo (reads 0), for
        low-remission surfaces; default 0.
    exclude_bodies : tuple of str
        Bodies whose whole subtree is invisible to the scanner; default the robot (``"base"``).
        Names missing from the model are ignored.
    exclude_prefixes : tuple of str
        Geoms whose names start with one of these are invisible too (default ``"robot_"``).
    geomgroup : tuple of int, optional
        Six 0/1 flags: which geom groups the rays see (MuJoCo ``mjvOption.geomgroup``);
        None sees every group.
    name : str
        Name of the visual site that :meth:`LaserScanner.mjcf_part` adds.
    """

    position: tuple[float, float, float] = (0.63, 0.63, 0.30)
    yaw: float = math.pi / 4
    n_beams: int = 811
    rate: float = 15.0
    range_min: float = 0.05
    range_max: float = 8.0
    range_noise_std: float = 0.02
    range_bias: float = 0.0
    dropout: float = 0.0
    exclude_bodies: tuple[str, ...] = ("base",)
    exclude_prefixes: tuple[str, ...] = ("robot_",)
    geomgroup: tuple[int, ...] | None = None
    name: str = "scanner"

    def __post_init__(self) -> None:
        """Raise :class:`~safecobot.errors.ConfigurationError` for a setting the device cannot have."""
        try:
            pos = np.asarray(self.position, dtype=float)
            nums = [
                float(v)
                for v in (
                    self.yaw,
                    self.rate,
                    self.range_min,
                    self.range_max,
                    self.range_noise_std,
                    self.range_bias,
                    self.dropout,
                )
            ]
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"scanner position and parameters must be numbers: {exc}") from None
        if pos.shape != (3,):
            raise ConfigurationError(f"scanner position must have shape (3,) [m], got {pos.shape}")
        if not (np.isfinite(pos).all() and all(math.isfinite(v) for v in nums)):
            raise ConfigurationError(
                f"scanner pose and parameters must be finite, got position {pos.tolist()}, "
                f"yaw/rate/ranges/noise/bias/dropout {nums}"
            )
        if (
            isinstance(self.n_beams, bool)
            or not isinstance(self.n_beams, (int, np.integer))
            or int(self.n_beams) not in BEAM_COUNTS
        ):
            raise ConfigurationError(
                f"n_beams must be one of {BEAM_COUNTS} (1 deg or 0.3333 deg over 270 deg), got {self.n_beams!r}"
            )
        if self.rate <= 0.0:
            raise ConfigurationError(f"scan rate must be > 0 Hz, got {self.rate}")
        if not 0.0 <= self.range_min < self.range_max:
            raise ConfigurationError(f"need 0 <= range_min < range_max, got {self.range_min}, {self.range_max} m")
        if self.range_noise_std < 0.0:
            raise ConfigurationError(f"range_noise_std must be >= 0 m, got {self.range_noise_std}")
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigurationError(f"dropout must be a probability in [0, 1), got {self.dropout}")
        if self.geomgroup is not None and len(self.geomgroup) != 6:
            raise ConfigurationError(f"geomgroup must hold 6 flags (MuJoCo groups 0..5), got {len(self.geomgroup)}")

    @classmethod
    def at_table_corner(
        cls,
        layout: CellLayout = CellLayout(),
        corner: tuple[int, int] = (1, 1),
        height: float = 0.30,
        clearance: float = 0.03,
        **kwargs,
    ) -> ScannerConfig:
        """Scanner just outside a corner of the robot table, looking diagonally away from it.

        Parameters
        ----------
        layout : CellLayout
            The cell whose table is used (its centre is under the robot base).
        corner : tuple of int
            Signs (sx, sy) in {-1, +1} choosing the corner.
        height : float
            Scan-plane height above the floor [m] (leg height; thesis Fig. 3.9).
        clearance : float
            Distance of the optical centre outside each of the two table faces [m], > 0.
        **kwargs
            Further :class:`ScannerConfig` fields (``n_beams``, ``range_max``, ...).
        """
        sx, sy = corner
        if sx not in (-1, 1) or sy not in (-1, 1):
            raise ConfigurationError(f"corner must be a pair of signs in {{-1, +1}}, got {corner!r}")
        if not clearance > 0.0:
            raise ConfigurationError(
                f"clearance must be > 0 m (a ray cast from inside the table hits it), got {clearance}"
            )
        base = layout.robot_base()
        hx, hy = layout.table_half[0], layout.table_half[1]
        pos = (float(base[0] + sx * (hx + clearance)), float(base[1] + sy * (hy + clearance)), float(height))
        return cls(position=pos, yaw=math.atan2(sy, sx), **kwargs)

    def beam_angles(self) -> np.ndarray:
        """Beam angles in the scanner frame, shape (n_beams,) [rad], -3 pi/4 ... +3 pi/4, CCW."""
        return np.linspace(-0.5 * FIELD_OF_VIEW, 0.5 * FIELD_OF_VIEW, int(self.n_beams))


@dataclass(frozen=True)
class LaserScan:
    """One scan with its ground truth.

    Attributes
    ----------
    time : float
        Simulation time of the scan [s] (all beams at this instant).
    index : int
        Scan counter (sample k of the 15 Hz schedule).
    angles : ndarray, shape (n,)
        Beam angles in the scanner frame [rad] (shared, read-only).
    ranges : ndarray, shape (n,)
        Measured ranges [m]; 0 = no echo (nothing within range, too close, or dropout).
    true_ranges : ndarray, shape (n,)
        Noise-free distance to the first surface the beam meets [m]; 0 where nothing lies within
        ``range_max``.
    hit_geom : ndarray of int32, shape (n,)
        MuJoCo geom id of that surface, -1 where ``true_ranges`` is 0.
    position : ndarray, shape (3,)
        Scanner origin in the world frame [m].
    yaw : float
        Scanner heading about the world z axis [rad].
    geom_names : tuple of str
        Names of all geoms of the model (index = geom id), shared with the scanner.
    """

    time: float
    index: int
    angles: np.ndarray
    ranges: np.ndarray
    true_ranges: np.ndarray
    hit_geom: np.ndarray
    position: np.ndarray
    yaw: float
    geom_names: tuple[str, ...] = field(repr=False)

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask (n,) of beams with an echo (``ranges > 0``)."""
        return self.ranges > 0.0

    @property
    def hit_names(self) -> list[str]:
        """Name of the geom each beam hit ('' where none), length n."""
        names = self.geom_names
        return [names[g] if g >= 0 else "" for g in self.hit_geom.tolist()]

    def points(self, frame: str = "scanner", truth: bool = False) -> np.ndarray:
        """Cartesian points of the valid echoes, shape (m, 2) [m].

        Parameters
        ----------
        frame : {"scanner", "world"}
            Scanner frame (x = middle beam) or the world xy plane.
        truth : bool
            Use ``true_ranges`` (and their mask) instead of the measured ranges.
        """
        if frame not in ("scanner", "world"):
            raise InputValueError(f"frame must be 'scanner' or 'world', got {frame!r}")
        r = self.true_ranges if truth else self.ranges
        keep = r > 0.0
        a = self.angles[keep] + (self.yaw if frame == "world" else 0.0)
        pts = np.column_stack((r[keep] * np.cos(a), r[keep] * np.sin(a)))
        if frame == "world":
            pts += self.position[:2]
        return pts


class LaserScanner(Scheduled):
    """A TiM5xx-like scanner bound to a compiled cell.

    Parameters
    ----------
    model : mujoco.MjModel
        The cell (from :func:`~safecobot.sim.load_cell`).
    config : ScannerConfig
    seed : int
        Seed of the noise generator (same seed, same scans).

    Notes
    -----
    Decided at construction: when every geom the scanner can see is a primitive (plane, sphere,
    capsule, ellipsoid, cylinder, box) and the model has no flexes, :meth:`cast` runs the culling
    fan kernel of :mod:`._ray_fan`, in which the robot's geoms simply do not take part; otherwise
    (a visible mesh, height field or SDF) it calls ``mujoco.mj_multiRay`` and continues beams that
    met the robot past it with ``mj_ray``. Both give MuJoCo's distances and geom ids. Visibility
    (alpha, group) is read at every scan, as MuJoCo does; should an edit make a mesh visible
    later, the scanner switches to ``mj_multiRay`` for good.

    Examples
    --------
    >>> scanner = LaserScanner(mj, ScannerConfig(n_beams=271), seed=1)   # doctest: +SKIP
    >>> if scanner.is_due(d.time):                                       # doctest: +SKIP
    ...     scan = scanner.scan(d)
    """

    def __init__(self, model, config: ScannerConfig = ScannerConfig(), seed: int = 0) -> None:
        import mujoco

        if not isinstance(model, mujoco.MjModel):
            raise InputTypeError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        if not isinstance(config, ScannerConfig):
            raise InputTypeError(f"config must be a ScannerConfig, got {type(config).__name__}")
        self._mujoco = mujoco
        self.model, self.config = model, config
        self.rng = np.random.default_rng(seed)
        self._normal = NormalBlocks(self.rng, (int(config.n_beams),), 16)  # 16 scans' noise per generator call
        self._no_noise = np.zeros(int(config.n_beams))
        self._no_noise.setflags(write=False)  # the layout of a NormalBlocks draw
        self._no_dropout = np.zeros(0, dtype=bool)
        self.clock = SampleClock(config.rate)
        n = int(config.n_beams)
        self.n_beams = n
        self.angles = config.beam_angles()
        self.angles.setflags(write=False)
        self.position = np.array(config.position, dtype=float)
        self.position.setflags(write=False)
        self.yaw = float(config.yaw)
        world = self.angles + self.yaw
        self._vec = np.ascontiguousarray(np.column_stack((np.cos(world), np.sin(world), np.zeros(n))).ravel())
        self._dist = np.empty(n)
        self._gid = np.empty(n, dtype=np.int32)
        self._one = np.empty(1, dtype=np.int32)
        self._group = None if config.geomgroup is None else np.array(config.geomgroup, dtype=np.uint8)
        self._checked = None  # the last MjData found to belong to the model
        self.geom_names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(model.ngeom))
        # invisible[g] for geom ids 0..ngeom-1; the extra last slot is index -1 (no hit).
        self._invisible = np.zeros(model.ngeom + 1, dtype=bool)
        ids = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in config.exclude_bodies)
        roots = {r for r in ids if r > 0}
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            while b > 0 and b not in roots:
                b = int(model.body_parentid[b])
            if b > 0 or any(self.geom_names[g].startswith(p) for p in config.exclude_prefixes):
                self._invisible[g] = True
        seen = ~self._invisible[:-1]
        self._fan = (
            RayFan(model, self._vec.reshape(n, 3), self._group, seen)
            if fan_castable(model, self._group, seen)
            else None
        )

    # ------------------------------------------------------------------ schedule (next_time, is_due: Scheduled)
    def reset(self, seed: int | None = None, t0: float = 0.0) -> None:
        """Restart the schedule at ``t0`` [s] and, if given, reseed the noise."""
        self.clock.reset(t0)
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self._normal = NormalBlocks(self.rng, (self.n_beams,), 16)

    def invisible_geoms(self) -> np.ndarray:
        """Ids of the geoms the scanner never sees (the robot), shape (m,) int."""
        return np.flatnonzero(self._invisible[:-1])

    # ------------------------------------------------------------------ measurement
    def cast(self, data) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free ray cast: distance (n,) [m] and geom id (n,) of the first visible surface.

        Distances are 0 and ids -1 where nothing visible lies within ``range_max``. Uses the geom
        poses of the last ``mj_kinematics`` / ``mj_forward`` / ``mj_step`` on ``data``. The returned
        arrays are new.

        Raises
        ------
        InputValueError
            If ``data`` is not an MjData of the scanner's model.
        NonFiniteError
            If a visible geom's pose is not finite (fan kernel only; ``mj_multiRay`` does not check).
        """
        if data is not self._checked:
            self._check_data(data)
        fan = self._fan
        if fan is not None:
            status, g, dist, gid = fan.cast_status(data, self.position, self.config.range_max, 0.0)
            if status == OK:
                return dist, gid
            if status != GEOM_TYPE:
                raise_for_status(status, {"scanner position": self.position}, detail=fan.status_detail(status, g))
            self._fan = None  # a mesh (or the like) became visible: MuJoCo's cast from now on
        return self._cast_multiray(data)

    def _check_data(self, data) -> None:
        """Raise InputValueError unless ``data`` belongs to the scanner's model (remembered once it does)."""
        m = self.model
        if data.geom_xpos.shape[0] != m.ngeom:
            raise InputValueError(
                f"data has {data.geom_xpos.shape[0]} geoms but the scanner's model has {m.ngeom}: "
                "pass the MjData of the model the scanner was built for"
            )
        self._checked = data

    def _cast_multiray(self, data) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`cast` with one ``mj_multiRay`` call, robot geoms looked past one by one."""
        m, mj = self.model, self._mujoco
        rmax = self.config.range_max
        dist, gid = self._dist, self._gid
        mj.mj_multiRay(m, data, self.position, self._vec, self._group, 1, -1, gid, dist, None, self.n_beams, rmax)
        blocked = self._invisible[gid]
        if blocked.any():  # a beam met the robot: look past it (rare at leg height)
            for i in np.flatnonzero(blocked).tolist():
                dist[i], gid[i] = self._cast_past_robot(data, i, float(dist[i]), int(gid[i]))
        miss = gid < 0
        miss |= dist > rmax
        dist, gid = dist.copy(), gid.copy()
        dist[miss] = 0.0
        gid[miss] = -1
        return dist, gid

    def _cast_past_robot(self, data, i: int, s: float, g: int) -> tuple[float, int]:
        """Continue beam i past robot geoms, one body excluded at a time; (distance, geom id)."""
        mj, m = self._mujoco, self.model
        v = self._vec[3 * i : 3 * i + 3]
        travelled = s
        for _ in range(4 * int(self._invisible.sum()) + 4):
            if g < 0 or not self._invisible[g]:
                return travelled, g
            travelled += 1e-9
            if travelled > self.config.range_max:
                break
            pnt = self.position + travelled * v
            d = mj.mj_ray(m, data, pnt, v, self._group, 1, int(m.geom_bodyid[g]), self._one)
            g = int(self._one[0])
            if d < 0.0:
                break
            travelled += d
        return 0.0, -1

    def scan(self, data) -> LaserScan:
        """Take one scan at ``data.time`` and advance the 15 Hz schedule.

        Returns
        -------
        LaserScan
            Measured ranges (true range + bias + N(0, sigma^2), limited to the working range;
            0 for no echo) with the noise-free ranges and hit geoms beside them.
        """
        c = self.config
        t = float(data.time)
        true_r, gid = self.cast(data)
        unit = self._normal.next() if c.range_noise_std > 0.0 else self._no_noise
        dropped = self.rng.random(self.n_beams) < c.dropout if c.dropout > 0.0 else self._no_dropout
        ranges = np.empty(self.n_beams)
        _MEASURED_RANGES.entry(
            true_r, gid, unit, c.range_noise_std, c.range_bias, c.range_min, c.range_max, dropped, ranges
        )
        index = self.clock.advance(t)
        return LaserScan(
            time=t,
            index=index,
            angles=self.angles,
            ranges=ranges,
            true_ranges=true_r,
            hit_geom=gid,
            position=self.position,
            yaw=self.yaw,
            geom_names=self.geom_names,
        )

    # ------------------------------------------------------------------ visual
    def mjcf_part(self, rgba: str = "0.95 0.8 0.1 1") -> MjcfPart:
        """A visual site for the scanner (a small cylinder plus a marker on its x axis).

        Sites take part neither in contacts nor in ray casts, so adding them changes no reading.
        """
        return scanner_mjcf_part(self.config, rgba)


def scanner_mjcf_part(config: ScannerConfig = ScannerConfig(), rgba: str = "0.95 0.8 0.1 1") -> MjcfPart:
    """MJCF sites marking the scanner of ``config`` (use before the model exists; see
    :meth:`LaserScanner.mjcf_part`)."""
    p = config.position
    h = 0.5 * config.yaw
    quat = f"{math.cos(h):.17g} 0 0 {math.sin(h):.17g}"
    body = (
        f'<body name="{config.name}_mount" pos="{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" quat="{quat}">'
        f'<site name="{config.name}" type="cylinder" size="0.03 0.035" rgba="{rgba}" group="2"/>'
        f'<site name="{config.name}_front" type="box" pos="0.03 0 0" size="0.006 0.006 0.02" '
        f'rgba="0.1 0.1 0.1 1" group="2"/></body>'
    )
    return MjcfPart(worldbody=body)
