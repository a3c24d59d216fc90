"""Opening a cell's real devices: the iiwa over KST, a SICK TiM, the IMU stream.

Each opener takes the device's part of the :class:`~.spec.CellSpec` and returns the runtime object
the loop uses, or raises a typed error naming the device's address and leaves nothing open:

* :func:`open_robot` - a connected :class:`~safecobot.interfaces.kst.KstClient` (the
  :class:`~safecobot.robots.Robot` protocol over KST) with the spec's model, checked to answer;
* :func:`open_scanner` - a streaming :class:`~.tim_source.TimScanSource` whose beam layout is the
  spec's model's;
* :func:`open_imus` - an :class:`~.imu_source.ImuStreamSource` bound to the spec's address;
* :func:`open_devices` - all of a cell's real devices, robot first (its clock is the sources'
  clock), everything opened so far closed again when a later one fails.

**Rate.** The KST robot's ``period`` is the loop's *shortest* cycle (:data:`KST_PERIOD`): each
``step()`` is one DirectServo round trip and sleeps only what is left of the period, so a loop
runs at the rate the round trip and its own computation allow (see
:mod:`safecobot.interfaces.kst.robot`). ``stream_timeout`` (:data:`KST_STREAM_TIMEOUT`) bounds how
long a cycle waits for the robot's reply before :class:`~safecobot.errors.DeviceTimeoutError`.

**Stopping.** :meth:`OpenedDevices.close` (and a loop that fails) first halts the robot
(``KstClient.halt``: zero velocity, then leave the servo mode), then closes the KST session
(``end``), the scanner's stream and the IMU socket.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import (
    ConfigurationError,
    DeviceConnectionError,
    DeviceTimeoutError,
    KstError,
    ProtocolError,
    StaleScanError,
)
from ..interfaces.kst import KstClient
from ..robots.model import RobotModel
from .addresses import DeviceAddress
from .imu_source import ImuStreamSource
from .perception import BACKGROUND_SCANS
from .spec import CellSpec, ImuSpec, RobotSpec, ScannerSpec, robot_model
from .tim_source import TimScanSource

log = logging.getLogger(__name__)

#: Shortest control cycle on a KST robot [s]: 250 Hz, about what KST clients sustain on a cell's
#: network (DirectServo round trip plus the loop's computation); slower cycles run at their own rate.
KST_PERIOD = 0.004
#: Longest wait for the reply to a streamed command [s] before the loop stops the robot.
KST_STREAM_TIMEOUT = 0.2
#: Timeout of the KST connect and of the main-thread requests (mode changes) [s].
KST_TIMEOUT = 3.0
#: Round trips measured when the robot is opened.
PING_COUNT = 20


def open_robot(
    spec: RobotSpec,
    model: RobotModel | None = None,
    *,
    period: float = KST_PERIOD,
    stream_timeout: float = KST_STREAM_TIMEOUT,
    timeout: float = KST_TIMEOUT,
    stale_after: float = 0.1,
) -> KstClient:
    """Connect to the robot's KST server and check that it answers (``getJointsPositions``).

    Parameters
    ----------
    spec : RobotSpec
        ``kind="kst"`` with host, port, model and flange.
    model : RobotModel, optional
        The robot's model (default :func:`robot_model` of ``spec``).
    period : float
        The shortest cycle [s]; raised to twice the measured round trip (whole milliseconds) when
        the link is slower than that, so that ``period`` is a cycle the robot sustains (logged).
    stream_timeout, timeout, stale_after : float
        See :class:`~safecobot.interfaces.kst.KstClient` [s].

    Raises
    ------
    ConfigurationError
        Not a KST robot spec, an unknown model, or a bad setting.
    DeviceConnectionError, DeviceTimeoutError
        Nothing listens at the address, or the server does not answer; the message names the
        address and what to check on the controller. A session that was opened is closed.
    """
    if spec.kind != "kst":
        raise ConfigurationError(f"open_robot opens a KST robot (kind 'kst'), got kind {spec.kind!r}")
    model = robot_model(spec) if model is None else model
    where = str(DeviceAddress("kst", spec.host, spec.port))
    try:
        client = KstClient(
            spec.host,
            spec.port,
            model=model,
            timeout=timeout,
            period=period,
            stream_timeout=stream_timeout,
            stale_after=stale_after,
        )
    except (DeviceConnectionError, DeviceTimeoutError) as exc:
        raise type(exc)(
            f"robot at {where}: {exc}. Is the KST server application (MatlabToolboxServer) started on the "
            "robot controller, and this PC on the controller's network (KONI port)?"
        ) from None
    try:
        client.joint_positions()
        rtt = float(np.median(client.update_delay(PING_COUNT)))
    except (DeviceConnectionError, DeviceTimeoutError, ProtocolError, KstError) as exc:
        client.close()
        raise DeviceConnectionError(f"robot at {where} does not answer as a KST server: {exc}") from None
    except BaseException:
        client.close()
        raise
    if 2.0 * rtt > client.period:
        slower = math.ceil(2.0 * rtt * 1e3) * 1e-3
        log.warning(
            "robot at %s: round trip %.2f ms; the control period is %.0f ms instead of %.0f ms",
            where,
            rtt * 1e3,
            slower * 1e3,
            client.period * 1e3,
        )
        client.period = slower
    log.info(
        "robot at %s: connected (%s, round trip %.2f ms, period %.0f ms)",
        where,
        model.name,
        rtt * 1e3,
        client.period * 1e3,
    )
    return client


def open_scanner(spec: ScannerSpec, clock: Callable[[], float] = time.monotonic) -> TimScanSource:
    """Connect to the TiM, check its beam layout against ``spec.model`` and start its stream.

    Raises
    ------
    ConfigurationError
        Not a TiM scanner spec, an unknown model, or a device whose layout is not the model's.
    DeviceConnectionError, DeviceTimeoutError, DeviceError
        See :class:`~.tim_source.TimScanSource`.
    """
    if spec.kind != "tim":
        raise ConfigurationError(f"open_scanner opens a TiM scanner (kind 'tim'), got kind {spec.kind!r}")
    return TimScanSource(
        DeviceAddress("tim", spec.host, spec.port), spec.model, clock=clock, stale_after=spec.stale_after
    )


def open_imus(spec: ImuSpec, clock: Callable[[], float] = time.monotonic) -> ImuStreamSource:
    """Bind the IMU stream's address with the spec's body-segment mapping.

    Raises
    ------
    ConfigurationError
        Not a UDP IMU spec, a bad mapping, or an address that cannot be bound.
    """
    if spec.kind != "udp":
        raise ConfigurationError(f"open_imus opens the IMU stream (kind 'udp'), got kind {spec.kind!r}")
    return ImuStreamSource(
        DeviceAddress("udp", spec.bind, spec.port), spec.mapping, clock=clock, stale_after=spec.stale_after
    )


def background_scans(source, count: int = BACKGROUND_SCANS, timeout: float | None = None) -> np.ndarray:
    """``count`` consecutive new scans of ``source`` (count, m) [m]: the laser background, read before
    the loop starts while the cell is empty.

    Raises
    ------
    StaleScanError
        Fewer than ``count`` scans within ``timeout`` [s] (default: twice the time they take at the
        source's rate, at least 5 s); the message names how many came.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ConfigurationError(f"count must be an int >= 1 (scans), got {count!r}")
    wait = max(5.0, 2.0 * count / source.rate_hz) if timeout is None else float(timeout)
    end = time.monotonic() + wait
    source.poll(0.0)  # a scan that arrived before this call may be older than the empty cell
    scans: list[np.ndarray] = []
    while len(scans) < count:
        if time.monotonic() > end:
            raise StaleScanError(
                f"the scanner delivered {len(scans)} of the {count} scans of the empty cell within {wait:g} s"
            )
        sample = source.poll(0.0)
        if sample is None:
            time.sleep(0.005)
            continue
        scans.append(np.asarray(sample.ranges, float))
    return np.array(scans)


@dataclass
class OpenedDevices:
    """A cell's real devices (None where the cell uses the twin's); :meth:`close` stops and releases them."""

    robot: KstClient | None = None
    scanner: TimScanSource | None = None
    imus: ImuStreamSource | None = None

    def close(self) -> bool:
        """Halt the robot, close its session, the scanner and the IMU stream (idempotent).

        Returns True when the robot took the stop (or there is none), False when it could not be
        told (then its own safety configuration must stop it; logged).
        """
        halted = True
        robot, self.robot = self.robot, None
        if robot is not None:
            halted = robot.halt()
            robot.close()
        for name in ("scanner", "imus"):
            source = getattr(self, name)
            setattr(self, name, None)
            if source is not None:
                source.close()
        return halted

    def __enter__(self) -> OpenedDevices:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_devices(spec: CellSpec, clock: Callable[[], float] | None = None) -> OpenedDevices:
    """Open every real device of ``spec``: the robot first, then the scanner and the IMU stream on
    its clock (``clock`` when given, else the robot's ``time``, else ``time.monotonic``).

    If one fails, the ones opened before are closed again (a robot that was connected is halted and
    its session ended) and the error propagates: no half-started cell is left behind.
    """
    opened = OpenedDevices()
    with contextlib.ExitStack() as undo:
        undo.callback(opened.close)
        if spec.robot.kind == "kst":
            opened.robot = open_robot(spec.robot)
        loop_clock = clock or (opened.robot.time if opened.robot is not None else time.monotonic)
        if spec.scanner.kind == "tim":
            opened.scanner = open_scanner(spec.scanner, loop_clock)
        if spec.imus.kind == "udp":
            opened.imus = open_imus(spec.imus, loop_clock)
        undo.pop_all()
    return opened


__all__ = [
    "KST_PERIOD",
    "KST_STREAM_TIMEOUT",
    "KST_TIMEOUT",
    "OpenedDevices",
    "PING_COUNT",
    "background_scans",
    "open_devices",
    "open_imus",
    "open_robot",
    "open_scanner",
]
