"""MJCF (MuJoCo XML) of the collaborative cell built from a :class:`~safecobot.robots.RobotModel`.

Kinematics, dynamics and the twin share one data source: every link body carries the model's
mass, COM and inertia, joints its limits, actuators its torque limits, and geoms its capsules.

Frames: link body i is placed in body i-1 at ``Trans(a_i, -sin(alpha_i) d_i, cos(alpha_i) d_i)
RotX(alpha_i)`` with a hinge about its local z, which equals the modified DH transform
``RotX(alpha_i) TransX(a_i) RotZ(q_i) TransZ(d_i)`` (RotZ and TransZ commute). The robot base
frame sits at ``base_pos`` on the table top, axes parallel to the world frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import ConfigurationError, InputShapeError, InputTypeError, InputValueError, NonFiniteError
from ..robots.model import RobotModel


def _vector_setting(value, name: str, positive: bool = False) -> np.ndarray:
    """A setting of three finite numbers [m] (> 0 with ``positive``), or ConfigurationError."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be 3 numbers [m], got {value!r}") from None
    if v.shape != (3,) or not np.isfinite(v).all() or (positive and not (v > 0.0).all()):
        raise ConfigurationError(f"{name} must be 3 finite numbers{' > 0' if positive else ''} [m], got {value!r}")
    return v


@dataclass(frozen=True)
class Box:
    """A static box obstacle: centre ``pos`` (3,) and half sizes ``half`` (3,) in the world frame [m]."""

    pos: tuple[float, float, float]
    half: tuple[float, float, float]
    name: str = "box"

    def __post_init__(self) -> None:
        _vector_setting(self.pos, "Box.pos")
        _vector_setting(self.half, "Box.half", positive=True)


@dataclass(frozen=True)
class CellLayout:
    """Geometry and servo settings of the simulated cell.

    Attributes
    ----------
    timestep : float
        Physics step [s] (1 kHz, the iiwa's servo rate, by default).
    table_half : tuple of float
        Half sizes of the robot table [m]; its top is at ``table_height``.
    table_height : float
        Height of the table top above the floor [m] (thesis cell: about 1 m).
    base_pos : tuple of float
        Robot base origin in the world frame [m]; default: centre of the table top.
    servo_kp, servo_kv : float
        Joint position-servo stiffness [N m/rad] and damping [N m s/rad] (per unit joint inertia
        they are scaled by nothing: one stiff servo per joint, saturated at ``tau_max``).
    obstacles : tuple of Box
        Static boxes in the cell.
    servo_ki : float
        Integral gain of the joint servos [N m/(rad s)] (:class:`~safecobot.sim.TwinRobot` only);
        0 (default) keeps the plain PD. An industrial position-controlled joint (the iiwa's cascaded
        position/velocity/current loop) has integral action and rejects a steady external torque;
        ``servo_kp / servo_ki`` is the integral time constant. See docs/twin.md for gains that are
        stable at 1 ms.
    servo_integral_limit : float
        Anti-windup: the integral torque stays within this fraction of each joint's ``tau_max``
        (in [0, 1]); the integral is also frozen while the drive saturates in the error's direction.
    servo_velocity_feedforward : bool
        Damp ``qd_target - qd`` instead of ``qd`` (:class:`~safecobot.sim.TwinRobot` only):
        ``qd_target`` is the finite difference of successive position targets (the controller is
        expected to stream every cycle) or the commanded velocity in velocity mode. False (default)
        keeps the servo's ``kv / kp`` (20 ms) lag behind a moving target.
    servo_feedforward_filter : float
        Time constant [s] of a first-order low-pass on that feed-forward velocity (0: the raw
        finite difference), as a drive takes it from its smoothed, interpolated set point.
    servo_setpoint_filter : float
        Time constant [s] of the drive's set-point filter (:class:`~safecobot.sim.TwinRobot` only):
        the servo (PD, integral, feed-forward) follows the streamed target through a first-order
        low-pass, the same on every joint, as an industrial drive follows its interpolated set
        point; the feed-forward velocity is then that smoothed target's derivative. 0 (default):
        the servo acts on the streamed target directly.
    servo_setpoint_filter2 : float
        Time constant [s] of a second stage of that set-point filter (needs ``servo_setpoint_filter``
        > 0): the servo follows the target through two first-order low-passes in series, a
        second-order filter whose output has a continuous velocity, hence a bounded acceleration,
        even for a step of the target. 0 (default): first order.
    servo_dynamics_feedforward : bool
        Model-based torque feed-forward (:class:`~safecobot.sim.TwinRobot` only; needs
        ``servo_velocity_feedforward``): the servo adds the inverse dynamics of its set point,
        ``M(q) qdd_ref + C(q, qd_ref) qd_ref`` (RNEA of the robot with the tool payload, measured q),
        to the gravity compensation it already has, so the PD only corrects what the model misses,
        as the model-based feed-forward of an industrial position-controlled joint (the iiwa's
        KUKA controller) does. ``qd_ref`` is the feed-forward velocity above, ``qdd_ref`` its
        finite difference smoothed by ``servo_acceleration_filter``. False (default) keeps g(q) only.
        Give it a smooth set point: through the second-order set-point filter (``servo_setpoint_filter2``)
        a step of the target costs a bounded torque; through a first-order one it is a jump of the set
        point's velocity, an acceleration impulse that saturates the drives for a cycle (and without a
        set-point filter a change of the streamed velocity, or of the velocity command, is one).
    servo_acceleration_filter : float
        Time constant [s] of a first-order low-pass on ``qdd_ref`` (0: the raw finite difference).
    """

    timestep: float = 0.001
    table_half: tuple[float, float, float] = (0.6, 0.6, 0.5)
    table_height: float = 1.0
    base_pos: tuple[float, float, float] | None = None
    servo_kp: float = 4000.0
    servo_kv: float = 80.0
    obstacles: tuple[Box, ...] = field(default_factory=tuple)
    servo_ki: float = 0.0
    servo_integral_limit: float = 0.3
    servo_velocity_feedforward: bool = False
    servo_feedforward_filter: float = 0.0
    servo_setpoint_filter: float = 0.0
    servo_setpoint_filter2: float = 0.0
    servo_dynamics_feedforward: bool = False
    servo_acceleration_filter: float = 0.0

    def __post_init__(self) -> None:
        """Raise :class:`~safecobot.errors.ConfigurationError` for a setting the cell cannot have."""
        for name in ("servo_velocity_feedforward", "servo_dynamics_feedforward"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigurationError(f"{name} must be a bool, got {getattr(self, name)!r}")
        numbers = {
            name: getattr(self, name)
            for name in (
                "timestep",
                "table_height",
                "servo_kp",
                "servo_kv",
                "servo_ki",
                "servo_integral_limit",
                "servo_feedforward_filter",
                "servo_setpoint_filter",
                "servo_setpoint_filter2",
                "servo_acceleration_filter",
            )
        }
        for name, v in numbers.items():
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ConfigurationError(f"{name} must be a number, got {v!r}")
            if not np.isfinite(v):
                raise ConfigurationError(f"{name} must be finite, got {v}")
        if not (self.timestep > 0.0 and self.servo_kp > 0.0):
            raise ConfigurationError(
                f"timestep and servo_kp must be > 0, got timestep={self.timestep} s, servo_kp={self.servo_kp} N m/rad"
            )
        for name in ("servo_kv", "servo_ki", "table_height"):
            if numbers[name] < 0.0:
                raise ConfigurationError(f"{name} must be >= 0, got {numbers[name]}")
        if not 0.0 <= self.servo_integral_limit <= 1.0:
            raise ConfigurationError(
                f"servo_integral_limit is a fraction of tau_max in [0, 1], got {self.servo_integral_limit}"
            )
        for name in (
            "servo_feedforward_filter",
            "servo_setpoint_filter",
            "servo_setpoint_filter2",
            "servo_acceleration_filter",
        ):
            if numbers[name] < 0.0:
                raise ConfigurationError(f"{name} must be a time constant >= 0 s, got {numbers[name]}")
        if self.servo_setpoint_filter2 > 0.0 and not self.servo_setpoint_filter > 0.0:
            raise ConfigurationError(
                f"servo_setpoint_filter2 ({self.servo_setpoint_filter2} s) is the second stage of the "
                "set-point filter: it needs servo_setpoint_filter > 0 s"
            )
        if self.servo_dynamics_feedforward and not self.servo_velocity_feedforward:
            raise ConfigurationError(
                "servo_dynamics_feedforward feeds the inverse dynamics of the set point forward with the "
                "velocity of the velocity feed-forward: it needs servo_velocity_feedforward=True"
            )
        _vector_setting(self.table_half, "table_half", positive=True)
        if self.base_pos is not None:
            _vector_setting(self.base_pos, "base_pos")
        if not (isinstance(self.obstacles, tuple) and all(isinstance(b, Box) for b in self.obstacles)):
            raise ConfigurationError(f"obstacles must be a tuple of Box, got {self.obstacles!r}")

    def robot_base(self) -> np.ndarray:
        """Robot base origin in the world frame (3,) [m]."""
        return np.array(self.base_pos if self.base_pos is not None else (0.0, 0.0, self.table_height))


#: The drives compensate gravity, like the iiwa's joint position control: MuJoCo adds each body's
#: gravity compensation to the actuator forces of the joints that carry it, within actuatorfrcrange.
_GRAVCOMP = ' gravcomp="1"'


def _v(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def _link_xml(model: RobotModel, i: int, gravcomp: bool) -> tuple[str, str]:
    """Opening tag and contents of link body i (0-based); returns (open+contents, close)."""
    al, a, d = model.alpha[i], model.a[i], model.d[i]
    pos = (a, -np.sin(al) * d, np.cos(al) * d)
    quat = (np.cos(al / 2), np.sin(al / 2), 0.0, 0.0)  # RotX(alpha), w first
    lines = [
        f'<body name="link{i + 1}" pos="{_v(pos)}" quat="{_v(quat)}"{_GRAVCOMP if gravcomp else ""}>',
        "  " + _inertial(model.mass[i], model.com[i], model.inertia[i]),
        f'  <joint name="joint{i + 1}" type="hinge" axis="0 0 1" limited="true"'
        f' range="{model.q_min[i]:.17g} {model.q_max[i]:.17g}"'
        + (
            f' actuatorgravcomp="true" actuatorfrcrange="{-model.tau_max[i]:.17g} {model.tau_max[i]:.17g}"'
            if gravcomp
            else ""
        )
        + "/>",
        f'  <site name="frame{i + 1}" size="0.005"/>',
    ]
    for k, c in enumerate(model.capsules):
        if c.link == i + 1:
            lines.append(
                f'  <geom name={quoteattr("robot_" + (c.name or str(k)))} class="robot" type="capsule"'
                f' fromto="{_v(c.start)} {_v(c.end)}" size="{c.radius:.17g}"/>'
            )
    return "\n".join(lines), "</body>"


@dataclass(frozen=True)
class MjcfPart:
    """A piece another module adds to the cell (the coworker, a sensor): raw MJCF fragments.

    Attributes
    ----------
    worldbody : str
        Elements placed inside ``<worldbody>`` (bodies, geoms, sites; mocap bodies for scripted motion).
    sensors : str
        Elements placed inside ``<sensor>``.
    assets : str
        Elements placed inside ``<asset>``.
    """

    worldbody: str = ""
    sensors: str = ""
    assets: str = ""


#: The joint servos as an industrial position-controlled joint (docs/twin.md, docs/handguiding.md): a
#: second-order drive set-point filter (two 15 ms stages, 30 ms mean delay, so the set point's
#: acceleration stays bounded) that the servo follows with velocity and model-based torque feed-forward
#: (the inverse dynamics of the set point, as KUKA's controller feeds it forward), integral action and a
#: 3x stiffer, about critically damped PD than the default (kp 12000 N m/rad keeps the lightest joint, 7,
#: inside the 1 ms step's stability: sqrt(kp / J7) dt = 1.5; kv 600 N m s/rad damps the heaviest, joint 2
#: with up to ~6 kg m^2, at zeta >= 1).
#:
#: Integral ki 360000 N m/(rad s) (T_i = kp / ki = 33 ms): the feed-forward does not know the operator's
#: hand, so the integral is what holds the joints against its force, as an industrial position-controlled
#: joint holds a 20 N hand force with negligible deflection. Its lag behind a changing hand torque is
#: ``(d tau_hand / dt) / ki``: a 20 N push with 0.3 s ramps held at the end pose of the hand-guiding -z
#: stroke moves the TCP off the push axis by 0.079 mm (0.136 mm at ki 180000;
#: tests/apps/test_handguide_scenarios.py).
#: Stability per joint (inertia J = M_jj, the other joints held): ``J s^3 + kv s^2 + kp s + ki`` is stable
#: for ``ki < kv kp / J``, i.e. J < 20 kg m^2. With the 1.2 kg hand-guiding tool the largest M_jj over the
#: hand-guiding strokes are 2.8 / 4.4 / 1.1 / 1.1 / 0.083 / 0.085 / 0.006 kg m^2 (joints 1-7): margins
#: kv kp / (J ki) of 7.2 / 4.5 / 18 / 18 / 240 / 240 / 3600, and 3.4 on joints 1-2 in their worst pose
#: (6.0 kg m^2, arm stretched horizontally). The 1 ms implicit-damping step has the same limit (within
#: 1 %); on the twin a step torque on any joint follows that model to 2 % of its peak (it returns swinging
#: 24-33 % through zero: the PI pair's damping kp / (2 sqrt(kv ki)) is 0.41; settled within 0.5 s), and
#: ki 15 % above joint 2's limit grows (tests/sim/test_servo_options.py).
#: The integral torque stays within 30 % of tau_max (anti-windup; the clamp is a torque, ki does not
#: change it): in the hand-guiding line and contact runs it peaks at 6.1 of joint 6's 12 N m and below
#: 20 % of the clamp on the others.
#: ``CellLayout(**PRECISION_SERVO)``; the hand-guiding scenarios use it.
PRECISION_SERVO = dict(
    servo_kp=12000.0,
    servo_kv=600.0,
    servo_ki=360000.0,
    servo_integral_limit=0.3,
    servo_velocity_feedforward=True,
    servo_setpoint_filter=0.015,
    servo_setpoint_filter2=0.015,
    servo_dynamics_feedforward=True,
)


def capsule_fixtures_part(capsules, base) -> MjcfPart:
    """Static capsules (k, 7) given in the robot base frame (start, end, radius) [m] as a cell part.

    ``base`` (3,) is the robot base origin in the world (``CellLayout.robot_base()``). The geoms are
    of the static class: the robot collides with them.
    """
    caps = np.asarray(capsules, dtype=float)
    if caps.ndim != 2 or caps.shape[1] != 7:
        raise InputShapeError(f"capsules must have shape (k, 7) (start, end, radius), got {caps.shape}")
    if not np.all(np.isfinite(caps)):
        raise NonFiniteError("capsules hold NaN or infinity")
    if np.any(caps[:, 6] <= 0):
        raise InputValueError(f"capsule radii must be > 0 m, got {caps[:, 6].tolist()}")
    base = np.asarray(base, dtype=float)
    if base.shape != (3,) or not np.isfinite(base).all():
        raise InputShapeError(f"base must be a finite point of shape (3,) [m], got {base.tolist()}")
    geoms = []
    for i, (a, b, r) in enumerate(zip(caps[:, :3] + base, caps[:, 3:6] + base, caps[:, 6])):
        geoms.append(
            f'    <geom name="fixture_{i}" class="static" type="capsule" fromto="{_v((*a, *b))}"'
            f' size="{r:.9g}" rgba="0.3 0.5 0.3 1"/>'
        )
    return MjcfPart(worldbody="\n".join(geoms) + "\n")


@dataclass(frozen=True)
class ToolLoad:
    """Rigid tool (or payload) carried at the flange, given in the TCP frame.

    Attributes
    ----------
    mass : float
        [kg], >= 0.
    com : tuple of float
        Centre of mass in the TCP frame [m].
    inertia : ndarray, shape (3, 3)
        Inertia about the COM, TCP-frame axes [kg m^2].

    ``RobotModel.with_payload(mass, com, inertia)`` is the same body merged into link n, so
    ``safecobot.dynamics`` on that model matches the twin carrying this tool.
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        if isinstance(self.mass, (bool, np.bool_)) or not isinstance(self.mass, (int, float, np.integer, np.floating)):
            raise ConfigurationError(f"tool mass must be a number [kg], got {self.mass!r}")
        if not (np.isfinite(self.mass) and self.mass >= 0.0):
            raise ConfigurationError(f"tool mass must be a finite number >= 0 kg, got {self.mass}")
        _vector_setting(self.com, "tool com")
        try:
            inertia = np.asarray(self.inertia, dtype=float)
        except (TypeError, ValueError):
            raise ConfigurationError(f"tool inertia must be a (3, 3) matrix [kg m^2], got {self.inertia!r}") from None
        if inertia.shape != (3, 3) or not np.isfinite(inertia).all():
            raise ConfigurationError(f"tool inertia must be a finite (3, 3) matrix [kg m^2], got {self.inertia!r}")


def cell_mjcf(
    model: RobotModel,
    layout: CellLayout = CellLayout(),
    *,
    tool: ToolLoad | None = None,
    actuators: bool = True,
    parts: tuple[MjcfPart, ...] = (),
    mujoco_gravcomp: bool = True,
) -> str:
    """MJCF text of the cell: floor, table, obstacles and the robot with servos, sites and sensors.

    Parameters
    ----------
    model : RobotModel
        The robot (without payload); its flange and tool transforms place the ``tool`` body and
        the ``flange`` and ``tcp`` sites.
    layout : CellLayout
    tool : ToolLoad, optional
        Mass carried by the ``tool`` body at the flange (the flange F/T sensor sees its weight).
    actuators : bool
        Add one gravity-compensated position servo per joint, its total torque limited to ``tau_max``.
    mujoco_gravcomp : bool
        Let MuJoCo add the gravity compensation to the servos (``gravcomp`` bodies routed through
        the actuators). ``False`` leaves it to the caller: :class:`~safecobot.sim.TwinRobot` adds
        ``g(q)`` from ``safecobot.dynamics`` to the servo targets itself, which is cheaper.
    parts : tuple of MjcfPart
        Further bodies and sensors (coworker, scanner, IMUs), inserted verbatim.

    Returns
    -------
    str
        The XML; load it with ``mujoco.MjModel.from_xml_string``.
    """
    if not isinstance(layout, CellLayout):
        raise InputTypeError(f"layout must be a CellLayout, got {type(layout).__name__}")
    base = layout.robot_base()
    tx, ty, tz = layout.table_half
    lines = [
        f"<mujoco model={quoteattr('cell-' + model.name)}>",
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{layout.timestep:.17g}" gravity="{_v(model.gravity)}" integrator="implicitfast"/>',
        "  <default>",
        '    <default class="robot"><geom contype="1" conaffinity="2" rgba="1 0.5 0.1 0.6"/></default>',
        '    <default class="static"><geom contype="2" conaffinity="1" rgba="0.6 0.6 0.6 1"/></default>',
        "  </default>",
        '  <visual><headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/></visual>',
        "  <asset>" + "".join(p.assets for p in parts) + "</asset>",
        "  <worldbody>",
        '    <light name="ceiling" pos="0 0 4" dir="0 0 -1" diffuse="0.6 0.6 0.6"/>',
        '    <geom name="floor" class="static" type="plane" size="5 5 0.1" rgba="0.9 0.9 0.9 1"/>',
        f'    <geom name="table" class="static" type="box" rgba="0.55 0.6 0.7 1"'
        f' pos="{_v((base[0], base[1], layout.table_height - tz))}" size="{_v((tx, ty, tz))}"/>',
    ]
    for b in layout.obstacles:
        lines.append(
            f'    <geom name={quoteattr("obstacle_" + b.name)} class="static" type="box"'
            f' pos="{_v(b.pos)}" size="{_v(b.half)}"/>'
        )
    lines.append(f'    <body name="base" pos="{_v(base)}">')
    lines.append('      <site name="base" size="0.01"/>')
    for c in model.capsules:
        if c.link == 0:
            lines.append(
                f'      <geom name={quoteattr("robot_" + c.name)} class="robot" type="capsule"'
                f' fromto="{_v(c.start)} {_v(c.end)}" size="{c.radius:.17g}"/>'
            )
    closes = []
    for i in range(model.n):
        opening, close = _link_xml(model, i, actuators and mujoco_gravcomp)
        indent = "      " + "  " * i
        lines.extend(indent + line for line in opening.split("\n"))
        closes.append(indent + close)
    # The tool: a body welded at the flange; the flange F/T sensor measures what it transmits.
    T_f, T_t = model.flange, model.tool
    indent = "      " + "  " * model.n
    lines.append(
        f'{indent}<body name="tool" pos="{_v(T_f[:3, 3])}" quat="{_v(_quat(T_f[:3, :3]))}"'
        f"{_GRAVCOMP if actuators and mujoco_gravcomp else ''}>"
    )
    if tool is not None and tool.mass > 0.0:
        R, p = T_t[:3, :3], T_t[:3, 3]
        lines.append(
            f"{indent}  "
            + _inertial(tool.mass, R @ np.asarray(tool.com, float) + p, R @ np.asarray(tool.inertia, float) @ R.T)
        )
    lines.append(f'{indent}  <site name="flange" size="0.01"/>')
    lines.append(f'{indent}  <site name="tcp" pos="{_v(T_t[:3, 3])}" quat="{_v(_quat(T_t[:3, :3]))}" size="0.01"/>')
    lines.append(f"{indent}</body>")
    lines.extend(reversed(closes))
    lines.append("    </body>")
    lines.extend(p.worldbody for p in parts if p.worldbody)
    lines.append("  </worldbody>")
    # The robot stands on the table: its base and first link must not collide with the world's geoms.
    first = "link1" if model.n >= 1 else "base"
    lines.append(f'  <contact><exclude body1="world" body2="base"/><exclude body1="world" body2="{first}"/></contact>')
    if actuators:
        lines.append("  <actuator>")
        for i in range(model.n):
            lines.append(
                f'    <position name="servo{i + 1}" joint="joint{i + 1}" kp="{layout.servo_kp:.17g}"'
                f' kv="{layout.servo_kv:.17g}" forcerange="{-model.tau_max[i]:.17g} {model.tau_max[i]:.17g}"/>'
            )
        lines.append("  </actuator>")
    lines.append("  <sensor>")
    for i in range(model.n):
        lines.append(f'    <jointactuatorfrc name="tau{i + 1}" joint="joint{i + 1}"/>')
    lines.append('    <force name="flange_force" site="flange"/>')
    lines.append('    <torque name="flange_torque" site="flange"/>')
    lines.append('    <accelerometer name="tcp_acc" site="tcp"/>')
    lines.extend(p.sensors for p in parts if p.sensors)
    lines.append("  </sensor>")
    lines.append("</mujoco>")
    return "\n".join(lines)


def _inertial(mass: float, com, inertia) -> str:
    I = np.asarray(inertia)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return f'<inertial pos="{_v(com)}" mass="{float(mass):.17g}" fullinertia="{_v(full)}"/>'


def _quat(R: np.ndarray) -> np.ndarray:
    from ..kinematics.rotations import quaternion_wxyz_from_matrix

    return quaternion_wxyz_from_matrix(R)


def load_cell(
    model: RobotModel,
    layout: CellLayout = CellLayout(),
    *,
    tool: ToolLoad | None = None,
    actuators: bool = True,
    parts: tuple[MjcfPart, ...] = (),
    explicit_pairs: bool = True,
    mujoco_gravcomp: bool = True,
):
    """Compile the cell: returns ``(mujoco.MjModel, mujoco.MjData)``.

    With ``explicit_pairs`` the contacts MuJoCo's geom filter admits are listed once as contact
    pairs (:mod:`.contact_pairs`): the same contacts, ~1 µs a step cheaper. ``mujoco_gravcomp``:
    see :func:`cell_mjcf`.
    """
    import mujoco

    from .contact_pairs import with_explicit_pairs

    xml = cell_mjcf(model, layout, tool=tool, actuators=actuators, parts=parts, mujoco_gravcomp=mujoco_gravcomp)
    mj = mujoco.MjModel.from_xml_string(xml)
    if explicit_pairs:
        mj = with_explicit_pairs(xml, mj)
    return mj, mujoco.MjData(mj)
