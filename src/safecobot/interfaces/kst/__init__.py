"""KUKA Sunrise Toolbox (KST): a robust client for the real iiwa and a simulated Sunrise server.

* :mod:`.codec` - the wire format as pure functions (Java numbers, mm and A-B-C only here);
* :mod:`.framing` - :class:`LineSplitter`, line framing of the byte stream;
* :mod:`.client` - :class:`KstClient`, every KST method group, implements the ``Robot`` protocol;
* :mod:`.motion` - jerk-limited PTP profiles (ruckig), lines, circles, arcs and ellipses;
* :mod:`.controller` - :class:`SunriseController`, the cabinet's control thread around any ``Robot``;
* :mod:`.server` - :class:`KstServer`, the simulated ``MatlabToolboxServer`` (``safecobot serve kst``);
* :mod:`.interaction` - :class:`DoubleHitDetector`.

Units above the codec are SI (m, rad, s, N, N m), poses 4x4. Nothing here is a safety function:
the robot's Sunrise safety configuration is. See ``docs/kst.md`` and the spec ``kst-protocol.md``.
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
