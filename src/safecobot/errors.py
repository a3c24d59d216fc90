"""Exception hierarchy of safecobot.

Every error raised for bad input derives from :class:`SafecobotError` and from the
matching built-in (``ValueError`` or ``TypeError``), so callers can catch either.
Messages say what was wrong and what is allowed.
"""

from __future__ import annotations


class SafecobotError(Exception):
    """Base class of every error safecobot raises on purpose."""


class InputShapeError(SafecobotError, ValueError):
    """An array argument has the wrong shape or number of dimensions."""


class InputTypeError(SafecobotError, TypeError):
    """An argument has a type that cannot be interpreted (e.g. a string where numbers are needed)."""


class NonFiniteError(SafecobotError, ValueError):
    """An input holds NaN or infinity, or a computation would produce them."""


class ModelError(SafecobotError, ValueError):
    """Robot model data are invalid (non-positive mass, bad limits, bad link number, ...)."""


class InertiaError(ModelError):
    """An inertia tensor is not symmetric, not positive definite or violates the triangle inequality."""


class JointLimitError(SafecobotError, ValueError):
    """A joint position, velocity or torque lies outside the model's limits."""


class SingularityError(SafecobotError, ValueError):
    """A matrix that must be inverted is (numerically) singular."""


class ConvergenceError(SafecobotError, RuntimeError):
    """An iterative solver did not reach its tolerance.

    Attributes
    ----------
    result : object
        The solver's last result (e.g. an :class:`~safecobot.kinematics.IKResult`), for diagnosis.
    """

    def __init__(self, message: str, result: object = None) -> None:
        super().__init__(message)
        self.result = result


class UnreachablePoseError(ConvergenceError):
    """Inverse kinematics found no joint configuration within limits that reaches the target pose."""


class ProtocolError(SafecobotError, ValueError):
    """Bytes on a wire do not follow the protocol (framing, field layout, values)."""


class FramingError(ProtocolError):
    """A frame of a byte stream is malformed: bad checksum, oversized, cut short, or not a frame at all.

    Attributes
    ----------
    reason : str
        ``"garbage"``, ``"cut"`` (a frame ended early), ``"checksum"``, ``"oversized"``, ``"length"`` or "".
    dialect : str
        Dialect of the offending frame where known (``"A"`` or ``"B"``), else "".
    """

    def __init__(self, message: str, reason: str = "", dialect: str = "") -> None:
        super().__init__(message)
        self.reason = reason
        self.dialect = dialect


class TelegramError(ProtocolError):
    """A telegram's fields are missing, truncated, out of range or inconsistent with each other.

    Attributes
    ----------
    field : str
        Name of the field that was wrong (e.g. ``"number of data"``), or "" when not one field.
    reason : str
        What was wrong with it: ``"truncated"`` (the telegram ends before it), ``"trailing"`` (bytes
        left after the last field), ``"syntax"`` (not a number/string of its type), ``"range"``
        (does not fit or is not allowed), ``"inconsistent"`` (contradicts another field), or "".
    """

    def __init__(self, message: str, field: str = "", reason: str = "") -> None:
        super().__init__(message)
        self.field = field
        self.reason = reason


class DeviceError(SafecobotError, RuntimeError):
    """A device refused a request with an error reply."""


class SopasError(DeviceError):
    """A SICK device answered ``sFA <code>``: the request was refused.

    Attributes
    ----------
    code : int
        SOPAS error code (0..26, see :data:`safecobot.interfaces.sick.SOPAS_ERRORS`).
    name : str
        Its SOPAS name, e.g. ``"Sopas_Error_METHODIN_ACCESSDENIED"``.
    request : str
        The request that was refused (readable form).
    """

    def __init__(self, message: str, code: int, name: str, request: str = "") -> None:
        super().__init__(message)
        self.code, self.name, self.request = code, name, request


class DeviceTimeoutError(SafecobotError, TimeoutError):
    """A device did not answer, or delivered no data, within the allowed time."""


class StaleScanError(DeviceTimeoutError):
    """No new scan arrived within the allowed time (the stream stalled or was never started)."""


class ConnectionClosedError(SafecobotError, ConnectionError):
    """The peer closed the connection (or it broke) while a reply or data were expected."""


class ImuStreamError(ProtocolError):
    """An IMU stream sample or datagram is invalid: bad magic, version or size, a non-finite value,
    a quaternion that is not unit, or a bad sensor name, id or sequence number."""


class ImuSendError(SafecobotError, OSError):
    """An IMU sample could not be sent for a lasting reason (closed sender, unusable address);
    transient network failures are counted instead of raised."""


class StaleSampleError(DeviceTimeoutError):
    """A sensor's newest sample is older than the consumer allows, or none has arrived."""


__all__ = [
    "SafecobotError",
    "InputShapeError",
    "InputTypeError",
    "NonFiniteError",
    "ModelError",
    "InertiaError",
    "JointLimitError",
    "SingularityError",
    "ConvergenceError",
    "UnreachablePoseError",
    "ProtocolError",
    "FramingError",
    "TelegramError",
    "DeviceError",
    "SopasError",
    "DeviceTimeoutError",
    "StaleScanError",
    "ConnectionClosedError",
    "ImuStreamError",
    "ImuSendError",
    "StaleSampleError",
]


class KstError(SafecobotError):
    """Base class of the errors of the KUKA Sunrise Toolbox (KST) client and simulated server."""


class KstNakError(KstError, DeviceError):
    """The KST server answered ``nak``: it refused or failed the request.

    Attributes
    ----------
    command : str
        The request (its first ``_``-separated token, e.g. ``"doPTPinCS"``), or "" when unknown.
    """

    def __init__(self, message: str, command: str = "") -> None:
        super().__init__(message)
        self.command = command


class KstStateError(KstError, RuntimeError):
    """A KST request is not possible in the client's current mode (e.g. a main-thread getter during
    DirectServo, which the real server would not answer until the servo stops)."""


class KstReplyError(KstError, ProtocolError):
    """A KST reply does not have the expected form (word, number of values, a non-number or NaN)."""


class StaleFeedbackError(DeviceTimeoutError):
    """The robot's newest feedback is older than the client allows (the stream stalled)."""


__all__ += ["KstError", "KstNakError", "KstStateError", "KstReplyError", "StaleFeedbackError"]


class InfeasiblePathError(SafecobotError, ValueError):
    """No time parametrisation of a path satisfies the limits (e.g. gravity alone exceeds a torque
    limit somewhere on the path, or the path cannot start or stop at rest).

    Attributes
    ----------
    index : int
        Grid point at which the controllable set became empty, or -1 when not one point.
    """

    def __init__(self, message: str, index: int = -1) -> None:
        super().__init__(message)
        self.index = index


__all__ += ["InfeasiblePathError"]


class ProgramFileError(SafecobotError, ValueError):
    """A taught-program file (``safecobot.apps.viewer.program``) cannot be read: not JSON, wrong
    format or version, or a step with a missing or bad field. ``path`` and ``where`` (e.g.
    ``"steps[2].position"``) say which file and which field."""

    def __init__(self, message: str, path: str = "", where: str = "") -> None:
        super().__init__(message)
        self.path = path
        self.where = where
