"""``KstClient``: a robust client of the KUKA Sunrise Toolbox server, and a ``Robot`` backend.

Every method group of KST (thesis Appendix B) in SI units (m, rad, s, N, N m; poses as 4x4
transforms, quaternions w-first); millimetres and A-B-C angles exist only in :mod:`.codec`. The
KST names (MATLAB's and iiwaPy3's, e.g. ``movePTPJointSpace``, ``getJointsPos``,
``realTime_startDirectServoJoints``) are static aliases of the Pythonic methods (:mod:`.names`):
**same SI arguments**.

The class is assembled from one layer per concern, each in its own module (see the package
docstring): :mod:`.transport`, :mod:`.streaming`, :mod:`.state`, :mod:`.motions`, :mod:`.guiding`,
:mod:`.robot`, :mod:`.names`. What it does that the original clients do not (docs/kst.md, "Timeouts and robustness"):

* line framing: several replies in one ``recv`` or one reply in several are both fine;
* a timeout on every blocking call, raising :class:`~safecobot.errors.DeviceTimeoutError`; the next
  request first **resynchronises** (drains late replies, then probes with ``getJointsPositions``);
  a motion's wait is bounded by its expected duration plus a margin (:mod:`.motions`);
* ``TCP_NODELAY``; ``sendall``; connect errors raise
  (:class:`~safecobot.errors.DeviceConnectionError`);
* the spellings and prefixes the real server understands (``startSmartImpedneceJoints``,
  ``jpEEfFrelEEF_`` for joints + force, ``DcSeCarJP_`` instead of the unhandled ``DcSeCarW_``),
  both ``done`` of an impedance stop read, ``getPin*``'s extra empty line skipped;
* main-thread requests that the server would not answer during a motion or servo mode are refused
  with :class:`~safecobot.errors.KstStateError` instead of hanging;
* every joint target is checked against the position limits, every streamed step and velocity
  against the speed limits, before anything is sent (:class:`~safecobot.errors.JointLimitError`);
  cached feedback older than ``stale_after`` raises :class:`~safecobot.errors.StaleFeedbackError`.

None of this is a safety function: the robot's own safety configuration (Sunrise) is.
"""

from __future__ import annotations

from ...robots.model import RobotModel
from . import codec
from .motions import HOME_POSITION, MOTION_MARGIN_REL, MOTION_MARGIN_S, TRANSPORT_POSITION
from .names import KstNames


class KstClient(KstNames):
    """Client of a KST server (the real ``MatlabToolboxServer`` or ``safecobot serve kst``).

    Parameters
    ----------
    host, port : str, int
        Server address (the robot's default IP 172.31.1.147, port 30001).
    model : RobotModel, optional
        The robot (default ``iiwa14()``): limits for the checks, kinematics and dynamics for the
        general-purpose methods, the TCP and the expected durations of motions. Its ``tool`` is the
        TCP; a non-identity tool is sent as ``TFtrans`` on connect so that the server's poses refer
        to the same TCP.
    timeout : float
        Timeout of every request [s] (connect included).
    motion_timeout : float
        Longest wait for a PTP motion's end [s]: the cap of the bounded wait (:mod:`.motions`), which
        normally gives up much earlier on a server that stopped answering.
    period : float
        Control period of the Robot protocol's ``step()`` [s] (servo streaming rate).
    stale_after : float
        Age beyond which cached streaming feedback is refused [s].
    stream_timeout : float, optional
        Timeout of the reply to a streamed target (servo and velocity modes) [s]; default ``timeout``.
        A control loop sets it to a few cycles, so that a robot that stops answering is noticed (and
        the loop stops) within them instead of after the main-thread timeout.
    ack_delay : float
        Pause after a main-thread acknowledgement before the next request [s]; works around the
        real server's race that erases a command arriving just after an ACK (docs/kst.md).
    nodelay : bool
        Set TCP_NODELAY (off only to measure what Nagle costs).
    connect : bool
        Connect now.

    Raises
    ------
    ConfigurationError
        A bad setting: an empty host, a port outside 1..65535, a model without 7 joints, a timeout,
        ``stream_timeout``, ``period`` or ``stale_after`` that is not a finite number > 0, a negative
        ``ack_delay``.
    DeviceConnectionError, DeviceTimeoutError
        With ``connect=True``: the server cannot be reached (refused; no answer within ``timeout``).

    Notes
    -----
    One client is one request/reply stream: use it from one thread at a time. ``requests`` counts
    the messages sent (each a round trip unless it is a target streamed with ``feedback="none"``),
    ``timeouts`` and ``resyncs`` the replies that did not come and the resynchronisations after them.
    """

    def __init__(
        self,
        host: str = codec.DEFAULT_ROBOT_IP,
        port: int = codec.DEFAULT_PORT,
        *,
        model: RobotModel | None = None,
        timeout: float = 3.0,
        motion_timeout: float = 300.0,
        period: float = 1e-3,
        stale_after: float = 0.1,
        ack_delay: float = 0.005,
        nodelay: bool = True,
        stream_timeout: float | None = None,
        connect: bool = True,
    ) -> None:
        super().__init__(
            host,
            port,
            model=model,
            timeout=timeout,
            motion_timeout=motion_timeout,
            period=period,
            stale_after=stale_after,
            ack_delay=ack_delay,
            nodelay=nodelay,
            stream_timeout=stream_timeout,
        )
        if connect:
            self.connect()


#: Every KST / iiwaPy3 method name the client answers to.
KST_NAMES = tuple(sorted(n for n in dir(KstClient) if not n.startswith("_") and any(c.isupper() for c in n)))

__all__ = ["KstClient", "KST_NAMES", "TRANSPORT_POSITION", "HOME_POSITION", "MOTION_MARGIN_S", "MOTION_MARGIN_REL"]
