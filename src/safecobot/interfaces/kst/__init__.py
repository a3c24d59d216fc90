"""KUKA Sunrise Toolbox (KST): a robust client for the real iiwa and a simulated Sunrise server.

Shared by both ends:

* :mod:`.codec` - the wire format as pure functions (Java numbers, mm and A-B-C only here);
* :mod:`.framing` - :class:`LineSplitter`, line framing of the byte stream;
* :mod:`.motion` - jerk-limited PTP profiles (ruckig), lines, circles, arcs and ellipses, and the
  nominal durations the client bounds its motion waits with.

The client, :class:`KstClient` (every KST method group; implements the ``Robot`` protocol), one
layer per concern, each building on the one before:

* :mod:`.transport` - settings, socket, line I/O, timeouts, resynchronisation, the pending motion's
  final reply, the main-thread guard;
* :mod:`.streaming` - DirectServo joints/Cartesian, velocity and SmartServo impedance modes, the
  streamed targets with their feedback variants, the streamed-step speed check;
* :mod:`.state` - getters and setters: joints, torques, TCP, flange pins and outputs, the tool;
* :mod:`.motions` - PTP, line, circle, arc, ellipse and torque-conditional motions, and the wait
  for their end, bounded by their expected duration;
* :mod:`.guiding` - hand guiding and the double hit on the tool;
* :mod:`.robot` - the ``Robot`` protocol (``time``, ``joint_positions``, ``step``, ...);
* :mod:`.names` - the KST (MATLAB) and iiwaPy3 names, declared statically;
* :mod:`.client` - :class:`KstClient` itself: the constructor and its documentation;

with :mod:`.checks` (the limit and unit checks before anything is sent, plain functions of a
model) and :mod:`.general` (KST's ``gen_*`` kinematics and dynamics, plain functions of a model).

**Why layered mixins, not composition.** A KST connection is one request/reply stream whose state
every method group reads and writes: a motion's final ``done`` may arrive in the middle of any
other exchange, a servo mode decides whether a getter goes through the main thread or the
streaming channel, and the streamed replies refresh the joint feedback the Robot protocol returns.
Separate objects would have to share all of that state (or forward ~100 public methods one by
one); a linear chain of classes, each module one concern that builds only on the layers below,
keeps one object with one state, lets each layer be read (and type-checked) against what it uses,
and leaves :class:`KstClient` the one public class with its constructor and methods.

The simulator:

* :mod:`.controller` - :class:`SunriseController`, the cabinet's control thread around any ``Robot``;
* :mod:`.server` - :class:`KstServer`, the simulated ``MatlabToolboxServer`` (``safecobot serve kst``);
* :mod:`.interaction` - :class:`DoubleHitDetector`.

Units above the codec are SI (m, rad, s, N, N m), poses 4x4. Nothing here is a safety function:
the robot's Sunrise safety configuration is. See ``docs/kst.md`` (and its sources).
"""

from .client import HOME_POSITION, KST_NAMES, TRANSPORT_POSITION, KstClient
from .codec import DEFAULT_PORT, DEFAULT_ROBOT_IP, abc_from_matrix, java_double, matrix_from_abc, parse_java_double
from .controller import Mode, Snapshot, SunriseController
from .framing import LineSplitter
from .interaction import DoubleHitDetector
from .server import KstServer

__all__ = [
    "KstClient",
    "KST_NAMES",
    "HOME_POSITION",
    "TRANSPORT_POSITION",
    "KstServer",
    "SunriseController",
    "Snapshot",
    "Mode",
    "LineSplitter",
    "DoubleHitDetector",
    "DEFAULT_PORT",
    "DEFAULT_ROBOT_IP",
    "java_double",
    "parse_java_double",
    "abc_from_matrix",
    "matrix_from_abc",
]
