"""``ImuSender``: streams IMU orientation samples as UDP datagrams (see :mod:`.wire`)."""

from __future__ import annotations

import errno
import logging
import os
import socket
import time
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

from ...errors import ConfigurationError, ImuSendError, ImuStreamError, InputTypeError
from .._lifecycle import check_port
from ._log import ThrottledLog
from .wire import SEQUENCE_MODULUS, THESIS_SENSOR_IDS, Frame, _frame, _int_in, encode_datagram, samples_of, sensor_name

log = logging.getLogger(__name__)

#: errno values of a send that may succeed on the next try: no buffer space, no route for the
#: moment, a port-unreachable report of an earlier datagram, an interrupted call.
TRANSIENT_ERRNOS = frozenset(
    getattr(errno, name)
    for name in (
        "EAGAIN",
        "EWOULDBLOCK",
        "ENOBUFS",
        "ENOMEM",
        "ECONNREFUSED",
        "EHOSTUNREACH",
        "ENETUNREACH",
        "ENETDOWN",
        "EHOSTDOWN",
        "EINTR",
    )
    if hasattr(errno, name)
)


class Datagram(NamedTuple):
    """An encoded datagram and the (sensor name, sequence number) of each sample it carries."""

    payload: bytes
    samples: tuple[tuple[str, int], ...]


def resolve_udp(host: str, port: int) -> tuple[int, tuple]:
    """(address family, socket address) of ``host``:``port`` for UDP.

    Raises
    ------
    ConfigurationError
        If ``host`` is not a str or cannot be resolved, or ``port`` is not an int in 0..65535.
    """
    if not isinstance(host, str):
        raise ConfigurationError(f"host must be an address or host name (str), got {type(host).__name__}")
    port = check_port(port, "UDP port")
    try:
        family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
    except socket.gaierror as exc:
        raise ConfigurationError(f"cannot resolve host {host!r}: {exc}") from exc
    return family, address


class ImuSender:
    """Sends orientation samples to one UDP address, numbering each sensor's samples.

    Parameters
    ----------
    host : str
        Receiver host (name or address).
    port : int
        Receiver UDP port.
    sensor_ids : mapping of str to int, optional
        Sensor id of each sensor name; default :data:`~.wire.THESIS_SENSOR_IDS` (the five thesis
        IMUs, ids 1-5). Sending a sensor not in the mapping raises :class:`ImuStreamError`.
    frame : Frame
        Reference frame tag of the orientations (default ``SENSOR_REFERENCE``, the twin's).
    batch : bool
        False (default): one datagram per sample, so one lost datagram loses one sample. True: the
        samples of one call go into one datagram (one instant of all sensors, one system call).
    first_sequence : int
        Sequence number of every sensor's first sample (default 0; others test the wrap).
    session : int, optional
        Sender id put in every header; default a random uint32, new for every sender, so a
        receiver tells a restarted sender from a reordered stream.
    clock : callable
        Send time stamp source, UNIX time [s] (default ``time.time``).

    Attributes
    ----------
    datagrams_sent : int
        Datagrams handed to the network stack.
    send_errors : int
        Datagrams dropped by a transient send failure (logged, not raised; the receiver sees a gap).

    Raises
    ------
    ConfigurationError
        A host that cannot be resolved, a port outside 0..65535, sensor ids that repeat or names
        the wire cannot carry, an unknown frame, or a first sequence number or session out of range.

    Notes
    -----
    The socket is non-blocking: a full send buffer drops the datagram (counted in ``send_errors``)
    instead of stalling the caller's real-time loop. Sequence numbers advance whether or not a
    datagram goes out, exactly as if the network had lost it.
    """

    def __init__(
        self,
        host: str,
        port: int,
        *,
        sensor_ids: Mapping[str, int] | None = None,
        frame: Frame = Frame.SENSOR_REFERENCE,
        batch: bool = False,
        first_sequence: int = 0,
        session: int | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        try:  # the wire's own checks, applied to settings
            self.sensor_ids = _checked_ids(THESIS_SENSOR_IDS if sensor_ids is None else sensor_ids)
            self.frame = _frame(frame)
            self.first_sequence = _int_in(first_sequence, 0, SEQUENCE_MODULUS - 1, "first_sequence")
            self.session = (
                int.from_bytes(os.urandom(4), "little")
                if session is None
                else _int_in(session, 0, 0xFFFFFFFF, "session")
            )
        except (ImuStreamError, InputTypeError) as exc:
            raise ConfigurationError(str(exc)) from None
        if not callable(clock):
            raise ConfigurationError(f"clock must be callable, got {type(clock).__name__}")
        self.batch = bool(batch)
        self.clock = clock
        family, self.address = resolve_udp(host, port)
        self._sock: socket.socket | None = socket.socket(family, socket.SOCK_DGRAM)
        self._sock.setblocking(False)
        self._next: dict[str, int] = {}
        self.datagrams_sent = 0
        self.send_errors = 0
        self._warn = ThrottledLog(log)

    # ------------------------------------------------------------------ numbering and packing
    def next_sequence(self, name: str) -> int:
        """The sequence number the next sample of ``name`` will get."""
        return self._next.get(name, self.first_sequence)

    def _ids_of(self, names: Sequence[str]) -> list[int]:
        try:
            return [self.sensor_ids[sensor_name(n)] for n in names]
        except KeyError as exc:
            raise ImuStreamError(
                f"no sensor id for sensor {exc.args[0]!r}; pass sensor_ids= with one for each "
                f"sensor (known: {dict(self.sensor_ids)})"
            ) from None

    def pack(
        self, names: Sequence[str], quat_wxyz, sensor_time, *, acc=None, gyro=None, frame: Frame | None = None
    ) -> list[Datagram]:
        """Number and encode one sample of each of k sensors, without sending.

        Parameters
        ----------
        names : sequence of str, length k
        quat_wxyz : array_like, shape (k, 4)
            Orientations (w, x, y, z) in ``frame``; unit within the wire tolerance.
        sensor_time : float or array_like, shape (k,)
            Sample times on the sensors' clock [s].
        acc, gyro : array_like, shape (k, 3), optional
            Specific force [m/s^2] and angular velocity [rad/s] in each sensor's frame.
        frame : Frame, optional
            Default the sender's ``frame``.

        Returns
        -------
        list of Datagram
            One per sample, or one holding all k when ``batch``.
        """
        names = tuple(names)
        ids = self._ids_of(names)
        if len(set(names)) != len(names):
            raise ImuStreamError(f"sensor names repeat in one call: {list(names)}")
        # Numbers are committed only once every sample is valid: a rejected call leaves no gap.
        seqs = [self.next_sequence(n) for n in names]
        samples = samples_of(
            names,
            quat_wxyz,
            sensor_time,
            seqs,
            ids,
            frame=self.frame if frame is None else _frame(frame),
            acc=acc,
            gyro=gyro,
        )
        for n, seq in zip(names, seqs):
            self._next[n] = (seq + 1) % SEQUENCE_MODULUS
        stamp = self.clock()
        groups = [samples] if self.batch else [[s] for s in samples]
        return [
            Datagram(encode_datagram(g, session=self.session, send_time=stamp), tuple((s.name, s.sequence) for s in g))
            for g in groups
        ]

    def pack_reading(self, reading, *, acc=None, gyro=None) -> list[Datagram]:
        """:meth:`pack` of an ``ImuReading``-like object (``names``, ``quat_wxyz`` (k, 4), ``time`` [s])."""
        return self.pack(reading.names, reading.quat_wxyz, reading.time, acc=acc, gyro=gyro)

    # ------------------------------------------------------------------ sending
    def transmit(self, datagram: Datagram | bytes) -> bool:
        """Send one encoded datagram; False (counted, logged) when a transient failure dropped it.

        Raises
        ------
        ImuSendError
            The sender is closed, or the send failed for a lasting reason (e.g. a broadcast
            address without permission, an oversized datagram).
        """
        payload = datagram.payload if isinstance(datagram, Datagram) else datagram
        if self._sock is None:
            raise ImuSendError("the IMU sender is closed")
        try:
            self._sock.sendto(payload, self.address)
        except OSError as exc:
            if exc.errno in TRANSIENT_ERRNOS:
                self.send_errors += 1
                self._warn.warning(
                    "IMU datagram to %s dropped: %s (%d send errors so far)", self.address, exc, self.send_errors
                )
                return False
            raise ImuSendError(f"sending an IMU datagram to {self.address} failed: {exc}") from exc
        self.datagrams_sent += 1
        return True

    def send(
        self, names: Sequence[str], quat_wxyz, sensor_time, *, acc=None, gyro=None, frame: Frame | None = None
    ) -> int:
        """:meth:`pack` and :meth:`transmit`; returns how many datagrams went out."""
        return sum(self.transmit(d) for d in self.pack(names, quat_wxyz, sensor_time, acc=acc, gyro=gyro, frame=frame))

    def send_reading(self, reading, *, acc=None, gyro=None) -> int:
        """Send every sensor of an ``ImuReading``-like object; returns how many datagrams went out."""
        return sum(self.transmit(d) for d in self.pack_reading(reading, acc=acc, gyro=gyro))

    def send_sample(self, name: str, quat_wxyz, sensor_time: float, *, acc=None, gyro=None) -> bool:
        """Send one sample of one sensor: ``quat_wxyz`` (4,) (w, x, y, z), ``sensor_time`` [s]."""
        return (
            self.send(
                (name,),
                [quat_wxyz],
                sensor_time,
                acc=None if acc is None else [acc],
                gyro=None if gyro is None else [gyro],
            )
            == 1
        )

    # ------------------------------------------------------------------ lifetime
    @property
    def closed(self) -> bool:
        return self._sock is None

    def close(self) -> None:
        """Close the socket (idempotent)."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> ImuSender:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return (
            f"ImuSender(to={self.address}, session={self.session:#010x}, batch={self.batch}, {state}, "
            f"sent={self.datagrams_sent}, send_errors={self.send_errors})"
        )


def _checked_ids(mapping: Mapping[str, int]) -> dict[str, int]:
    if not isinstance(mapping, Mapping):
        raise InputTypeError(f"sensor_ids must be a mapping of name to id, got {type(mapping).__name__}")
    ids = {sensor_name(k): _int_in(v, 0, 0xFFFF, f"sensor id of {k!r}") for k, v in mapping.items()}
    if len(set(ids.values())) != len(ids):
        raise ImuStreamError(f"sensor ids must be unique, got {ids}")
    return ids
