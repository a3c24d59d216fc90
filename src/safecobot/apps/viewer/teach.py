"""Teach mode: programming by demonstration with precision hand-guiding, as the page drives it.

:class:`TeachSession` owns the loop of one robot: while teaching it runs the precision hand-guiding
controller (:class:`~safecobot.control.handguide.PreciseHandGuiding`) on the measured F/T wrench
every control cycle; ``save_pose`` appends the exact TCP pose (from the measured joints) to the
program, ``gripper`` sets the gripper output and appends the command, and ``play`` hands the robot
to a :class:`~safecobot.apps.viewer.player.ProgramPlayer`. The page's buttons and the headless
example call the same methods.

On the twin the operator's hand is a :class:`~safecobot.apps.viewer.hand.VirtualHand` (``jog``
pushes it); on a real robot the operator's hand pushes the real handle and ``hand`` is None.
:func:`twin_teach_session` builds the twin's session, :func:`kst_teach_session` a real iiwa's
through :class:`~safecobot.interfaces.kst.KstClient` (what ``safecobot view teach --kst HOST``
runs): the same robot model (media flange, TCP at the handle), so a program taught on one plays on
the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ... import kinematics
from ...control.handguide import REST, HandGuidingInfo, HandGuidingTool, PreciseHandGuiding
from ...control.program import GripperStep, MoveStep, Program
from ...errors import ConfigurationError, DeviceTimeoutError, InputValueError, SafecobotError
from ...interfaces.kst.codec import DEFAULT_PORT
from .hand import VirtualHand
from .player import PlayerConfig, ProgramPlayer

#: The teach tool's handle (the TCP) beyond the flange, along the flange z axis [m].
HANDLE_OFFSET = 0.12
#: The teach tool's mass [kg] and centre of mass in the TCP frame [m] (the twin carries it as a ToolLoad).
TOOL_MASS, TOOL_COM_TCP = 1.2, (0.0, 0.0, -0.05)

AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0), "-z": (2, -1.0)}
TEACH, PLAY = "teach", "play"


@dataclass(frozen=True)
class JogConfig:
    """A jog push of the virtual hand: ``force`` [N] for ``duration`` [s] (20 N moves ~0.1 m/s)."""

    force: float = 20.0
    duration: float = 0.6

    def __post_init__(self) -> None:
        if not (math.isfinite(self.force) and 0.0 < self.force <= 60.0):
            raise ConfigurationError(f"jog force must lie in (0, 60] N, got {self.force}")
        if not (math.isfinite(self.duration) and 0.3 <= self.duration <= 5.0):
            raise ConfigurationError(f"jog duration must lie in [0.3, 5] s, got {self.duration}")


class TeachSession:
    """Teach and play back a program on ``robot``.

    Parameters
    ----------
    robot : Robot
        Any Robot-protocol backend (``TwinRobot`` with ``hand.apply`` among its hooks, or ``KstClient``).
    tool : HandGuidingTool
        The F/T sensor mounting and the tool load the hand-guiding controller removes.
    hand : VirtualHand, optional
        The twin's virtual hand (None on a real robot).
    robot_name : str
        Stored in the program file (e.g. ``"iiwa14"``).
    jog, player : JogConfig, PlayerConfig
        The virtual hand's push and the playback settings.
    settle_speed, settle_distance : float
        The robot is at rest when every joint is slower than ``settle_speed`` [rad/s] and the
        measured TCP is within ``settle_distance`` [m] of the commanded one.
    release : callable, optional
        Called once by :meth:`close`: hands the robot back (for a KST connection: leave DirectServo,
        send ``end``, close the socket). None when the session does not own its robot (the twin).
    """

    def __init__(
        self,
        robot,
        tool: HandGuidingTool,
        hand: VirtualHand | None = None,
        *,
        robot_name: str = "",
        jog: JogConfig = JogConfig(),
        player: PlayerConfig = PlayerConfig(),
        settle_speed: float = 5e-4,
        settle_distance: float = 1e-5,
        release=None,
    ) -> None:
        if not (math.isfinite(settle_speed) and settle_speed > 0):
            raise ConfigurationError(f"settle_speed must be a finite speed > 0 rad/s, got {settle_speed}")
        if not (math.isfinite(settle_distance) and settle_distance > 0):
            raise ConfigurationError(f"settle_distance must be a finite length > 0 m, got {settle_distance}")
        self.settle_speed, self.settle_distance = float(settle_speed), float(settle_distance)
        self._q_cmd: np.ndarray | None = None
        self.robot, self.model, self.hand = robot, robot.model, hand
        self.guide = PreciseHandGuiding(self.model, tool)
        self.guide.reset(robot.joint_positions())
        self.program = Program((), robot_name, self.model.n)
        self.jog_config, self.player_config = jog, player
        self.mode = TEACH
        self.player: ProgramPlayer | None = None
        self.info: HandGuidingInfo | None = None
        self.gripper_open = True
        self._release = release

    @property
    def can_jog(self) -> bool:
        """Whether the jog commands exist here (only on the twin, which has a virtual hand)."""
        return self.hand is not None

    def close(self) -> None:
        """Hand the robot back (see ``release``); idempotent, and a no-op for a session without one.

        Call it from the thread that drives the robot (the page's robot thread does), or after that
        thread has ended.
        """
        release, self._release = self._release, None
        if release is not None:
            release()

    # ------------------------------------------------------------------ state
    def tcp_pose(self) -> np.ndarray:
        """Measured TCP pose (4, 4), base frame."""
        return kinematics.tcp_pose(self.model, self.robot.joint_positions())

    @property
    def at_rest(self) -> bool:
        """Teaching, no push in progress, the controller commands no motion, every joint is slower
        than ``settle_speed`` [rad/s] and the measured TCP is within ``settle_distance`` [m] of the
        commanded one (the servo has caught up: a saved pose is where the robot stands)."""
        if self.mode != TEACH:
            return False
        if self.hand is not None and self.hand.pushing(self.robot.time()):
            return False
        if self.info is not None and (self.info.moving or self.info.group != REST):
            return False
        if float(np.max(np.abs(self.robot.joint_velocities()))) > self.settle_speed:
            return False
        if self._q_cmd is None:
            return True
        lag = (
            kinematics.tcp_pose(self.model, self.robot.joint_positions())[:3, 3]
            - kinematics.tcp_pose(self.model, self._q_cmd)[:3, 3]
        )
        return float(np.linalg.norm(lag)) <= self.settle_distance

    # ------------------------------------------------------------------ commands
    def jog(self, axis: str) -> None:
        """Start a push of the virtual hand along ``axis`` (``"+x"``, ``"-z"``, ...; base frame)."""
        if axis not in AXES:
            raise InputValueError(f"axis must be one of {', '.join(AXES)}, got {axis!r}")
        if self.hand is None:
            raise ConfigurationError("jog needs the twin's virtual hand; on a real robot push the handle")
        if self.mode != TEACH:
            raise ConfigurationError("jog is only available in teach mode (the program is playing)")
        i, sign = AXES[axis]
        f = np.zeros(3)
        f[i] = sign * self.jog_config.force
        self.hand.push(f, self.jog_config.duration, self.robot.time())

    def save_pose(self, name: str | None = None) -> MoveStep:
        """Append the current TCP pose (exact, from the measured joints) as a move step."""
        if self.mode != TEACH:
            raise ConfigurationError("save pose is only available in teach mode")
        q = np.array(self.robot.joint_positions(), dtype=float)
        name = name if name is not None else f"P{len(self.program.moves) + 1}"
        step = MoveStep.from_pose(kinematics.tcp_pose(self.model, q), q, name)
        self.program = self.program.append(step)
        return step

    def gripper(self, open_: bool, output: int = 0) -> GripperStep:
        """Open or close the gripper now (output on = closed) and append the command to the program."""
        if self.mode != TEACH:
            raise ConfigurationError("the gripper is only commanded from the page in teach mode")
        step = GripperStep(bool(open_), output)
        self.robot.set_digital_output(output, not step.open)
        self.gripper_open = step.open
        self.program = self.program.append(step)
        return step

    def clear(self) -> None:
        self.program = Program((), self.program.robot, self.model.n)

    def load(self, program: Program) -> None:
        if program.n != self.model.n:
            raise InputValueError(f"the program is for {program.n} joints, the robot has {self.model.n}")
        self.program = program

    def play(self) -> ProgramPlayer:
        """Switch to playback of the program (checked for reachability first)."""
        if not self.program.moves:
            raise ConfigurationError("the program has no poses to play; save a pose first")
        if self.hand is not None:
            self.hand.release()
        self.player = ProgramPlayer(self.robot, self.program, self.player_config)
        self.mode = PLAY
        return self.player

    def stop(self) -> None:
        """Back to teach mode where the robot is now."""
        self.mode = TEACH
        self.guide.reset(self.robot.joint_positions())
        self.info = None
        self._q_cmd = None

    # ------------------------------------------------------------------ loop
    def tick(self) -> None:
        """One control cycle of the current mode."""
        if self.mode == PLAY:
            assert self.player is not None  # play() sets it with the mode
            if not self.player.tick():
                for s in self.program.steps:
                    if isinstance(s, GripperStep):
                        self.gripper_open = s.open
                self.stop()
            return
        r = self.robot
        t = r.time()
        q_goal, self.info = self.guide.step(r.joint_positions(), r.flange_wrench(), t=t, wrench_time=t)
        r.command_joint_positions(q_goal)
        self._q_cmd = q_goal
        r.step()

    def run_until_rest(self, max_seconds: float = 10.0) -> None:
        """Tick until the current push is over and the robot rests (or the program has played)."""
        n = int(max_seconds / self.robot.period)
        for _ in range(n):
            self.tick()
            if self.mode == TEACH and self.at_rest:
                return
        raise DeviceTimeoutError(f"the robot did not come to rest within {max_seconds} s")


def _compile_kernels(model, tool: HandGuidingTool, q: np.ndarray) -> None:
    """Run the hand-guiding step and the player's IK once, off the robot, at ``q`` [rad].

    On a cold Numba cache their first calls compile (about 1 s); done before DirectServo starts, no
    1 kHz cycle waits for them and the robot is never left without a fresh target."""
    guide = PreciseHandGuiding(model, tool)
    guide.reset(q)
    guide.step(q, np.zeros(6), t=0.0, wrench_time=0.0)
    kinematics.inverse(model, kinematics.tcp_pose(model, q), q)


def teach_model(robot_name: str = "iiwa14"):
    """The teach mode's robot model: ``robot_name`` (iiwa14 or iiwa7) with the electric media flange
    and the TCP at the tool's handle, ``HANDLE_OFFSET`` beyond the flange (flange z axis)."""
    from ... import robots

    if robot_name not in ("iiwa14", "iiwa7"):
        raise ConfigurationError(f"robot must be iiwa14 or iiwa7, got {robot_name!r}")
    T_handle = np.eye(4)
    T_handle[2, 3] = HANDLE_OFFSET
    return getattr(robots, robot_name)("media_flange_electric", tool=T_handle)


def twin_teach_session(robot_name: str = "iiwa14", *, hooks=(), coworker=None, **kwargs):
    """A :class:`TeachSession` on a fresh twin: the iiwa with the electric media flange, a 1.2 kg
    tool with its handle 0.12 m beyond the flange (the TCP), the virtual hand, an industrial position
    servo (``PRECISION_SERVO``: integral action, velocity feed-forward), at ``HOME``."""
    from ... import robots
    from ...sim import PRECISION_SERVO, CellLayout, ToolLoad, TwinRobot

    model = teach_model(robot_name)
    load = ToolLoad(TOOL_MASS, TOOL_COM_TCP, np.eye(3) * 3e-3)
    hand = VirtualHand()
    servo = cast(dict[str, Any], PRECISION_SERVO)  # CellLayout fields of several types (gains, switches)
    robot = TwinRobot(
        model, CellLayout(**servo), tool=load, q0=robots.HOME, hooks=(hand.apply, *hooks), coworker=coworker
    )
    robot.command_joint_positions(robots.HOME)
    robot.step(300)
    tool = HandGuidingTool.at_flange(model, load.mass, load.com)
    return TeachSession(robot, tool, hand, robot_name=robot_name, **kwargs)


def kst_teach_session(
    host: str,
    port: int = DEFAULT_PORT,
    robot_name: str = "iiwa14",
    *,
    tool: HandGuidingTool | None = None,
    timeout: float = 3.0,
    **kwargs,
) -> TeachSession:
    """A :class:`TeachSession` on a real iiwa through the KUKA Sunrise Toolbox server at ``host:port``.

    Connects a :class:`~safecobot.interfaces.kst.KstClient` with :func:`teach_model` (the twin's
    teach model: the TCP is sent to the server as ``TFtrans``, so poses refer to the handle) and
    enters DirectServo joints (``realTime_startDirectServoJoints``): the precision hand-guiding
    controller streams joint positions every cycle and reads the hand's wrench through
    :meth:`~safecobot.interfaces.kst.KstClient.flange_wrench` (estimated from the external joint
    torques, which come with the streamed targets). There is no virtual hand (``hand=None``): the
    operator pushes the real handle, and ``jog`` is refused. :meth:`TeachSession.close` leaves
    DirectServo, sends ``end`` and closes the socket.

    Parameters
    ----------
    host, port : str, int
        The KST server (``MatlabToolboxServer`` on the robot, default port 30001, or ``safecobot serve kst``).
    robot_name : str
        iiwa14 or iiwa7: must be the robot behind the server.
    tool : HandGuidingTool, optional
        The load the wrench reading still contains. Default: the sensor at the flange, the handle at
        the TCP, **no mass** - Sunrise's external torques exclude the tool when its load data are
        configured (and the simulated server's twin models its tool the same way). Give the tool's
        mass and COM here if the robot controller does not know them.
    timeout : float
        Timeout of every KST request, the connect included [s].
    **kwargs
        Passed to :class:`TeachSession` (``jog``, ``player``, ``settle_speed``, ...).

    Raises
    ------
    ConfigurationError
        A malformed host or port (from the client), or an unknown ``robot_name``.
    DeviceConnectionError, DeviceTimeoutError
        If no KST server answers at ``host:port`` (nothing is left open).
    """
    from ...interfaces.kst import KstClient

    model = teach_model(robot_name)
    client = KstClient(host, port, model=model, timeout=timeout, connect=False)  # checks host and port
    client.connect()

    def release() -> None:
        try:
            client.stop_servo()
        finally:
            client.close()

    try:
        if tool is None:
            tool = HandGuidingTool.at_flange(model, 0.0)
        _compile_kernels(model, tool, client.joint_positions())
        client.start_joint_servo()
        return TeachSession(client, tool, None, robot_name=robot_name, release=release, **kwargs)
    except BaseException:
        try:
            release()
        except (SafecobotError, OSError):  # the first error is the one to report
            client.disconnect()
        raise


__all__ = [
    "TeachSession",
    "JogConfig",
    "AXES",
    "TEACH",
    "PLAY",
    "HANDLE_OFFSET",
    "TOOL_MASS",
    "TOOL_COM_TCP",
    "teach_model",
    "twin_teach_session",
    "kst_teach_session",
]
