"""The exceptions safecobot raises on purpose: one taxonomy, each class also a built-in.

Every class derives from :class:`SafecobotError` and from the built-in exception that matches its
meaning (``ValueError``, ``TypeError``, ``TimeoutError``, ``ConnectionError``, ``RuntimeError``,
``OSError``), so callers can catch either. Messages say what was wrong and what is allowed.
docs/errors.md lists the whole tree with examples; in short:

============================  ==================  =====================================================
class                         built-in            raised when
============================  ==================  =====================================================
``InputShapeError``           ``ValueError``      an array argument has the wrong shape or ndim
``InputTypeError``            ``TypeError``       an argument has a type that cannot be interpreted
``InputValueError``           ``ValueError``      an argument's value is outside what is allowed
``NonFiniteError``            ``ValueError``      an input holds NaN/inf, or a result would
``JointLimitError``           ``ValueError``      a joint position, velocity or torque exceeds a limit
``ModelError``                ``ValueError``      robot model data are invalid
``ConfigurationError``        ``ValueError``      a setting (of a controller, device, server, scenario,
                                                  CLI option or file) is invalid
``FileFormatError``           ``ValueError``      a file's content cannot be read as what it claims
``SingularityError`` ...      ``ValueError`` ...  a numerical method cannot proceed
``ProtocolError``             ``ValueError``      bytes on a wire break the protocol
``DeviceError``               ``RuntimeError``    a device refused a request
``DeviceConnectionError``     ``ConnectionError`` a connection cannot be made or broke
``DeviceTimeoutError``        ``TimeoutError``    a device or data stream did not answer in time
============================  ==================  =====================================================

The kernels' status codes map onto these classes in one place, :mod:`safecobot._kernel_call`.
"""

from __future__ import annotations


class SafecobotError(Exception):
    """Base class of every error safecobot raises on purpose."""


# ---------------------------------------------------------------------- bad arguments of a call
class InputError(SafecobotError):
    """Base class of the errors about the arguments of a call (shape, type, value)."""


class InputShapeError(InputError, ValueError):
    """An array argument has the wrong shape or number of dimensions."""


class InputTypeError(InputError, TypeError):
    """An argument has a type that cannot be interpreted (e.g. a string where numbers are needed)."""


class InputValueError(InputError, ValueError):
    """An argument's value lies outside what is allowed: a negative radius, an unknown method name,
    a link number that does not exist, an index out of range."""


class NonFiniteError(InputValueError):
    """An input holds NaN or infinity, or a computation would produce them."""


class JointLimitError(InputValueError):
    """A joint position, velocity or torque lies outside the model's limits."""


class ScanValueError(InputValueError):
    """A laser scan holds numbers that cannot be what they claim: a negative range, beam angles that
    are not strictly increasing, or a scan time that does not advance."""


# ---------------------------------------------------------------------- data and settings
class ModelError(SafecobotError, ValueError):
    """Robot model data are invalid (non-positive mass, bad limits, inconsistent DH table, ...)."""


class InertiaError(ModelError):
    """An inertia tensor is not symmetric, not positive definite or violates the triangle inequality."""


class ConfigurationError(SafecobotError, ValueError):
    """A setting is invalid: a controller gain, a device's host, port or timeout, a scenario option,
    a command-line option or a value in a configuration file (out of range, unknown name, wrong type)."""


class FileFormatError(SafecobotError, ValueError):
    """A file cannot be read as what it claims to be: not the expected format, corrupt, truncated, an
    unknown version, or a missing or bad field. A file that does not exist raises the built-in
    ``FileNotFoundError`` instead.

    Attributes
    ----------
    path : str
        The file, where known.
    where : str
        The field or entry that was wrong (e.g. ``"steps[2].position"``), or "".
    """

    def __init__(self, message: str, path: str = "", where: str = "") -> None:
        super().__init__(message)
        self.path = path
        self.where = where


class ProgramFileError(FileFormatError):
    """A taught-program file (``safecobot.control.program``) cannot be read: not JSON, wrong
    format or version, or a step with a missing or bad field."""


# ---------------------------------------------------------------------- numerical methods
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


# ---------------------------------------------------------------------- wires and devices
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


class ImuStreamError(ProtocolError):
    """An IMU stream sample or datagram is invalid: bad magic, version or size, a non-finite value,
    a quaternion that is not unit, or a bad sensor name, id or sequence number."""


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


class DeviceConnectionError(SafecobotError, ConnectionError):
    """A connection to a device or server could not be made (refused, unreachable) or broke."""


class ConnectionClosedError(DeviceConnectionError):
    """The peer closed the connection (or it broke) while a reply or data were expected."""


class DeviceTimeoutError(SafecobotError, TimeoutError):
    """A device did not answer, or delivered no data, within the allowed time."""


class StaleScanError(DeviceTimeoutError):
    """No new scan arrived within the allowed time (the stream stalled or was never started)."""


class StaleSampleError(DeviceTimeoutError):
    """A sensor's newest sample is older than the consumer allows, or none has arrived."""


class StaleFeedbackError(DeviceTimeoutError):
    """The robot's newest feedback is older than the client allows (the stream stalled)."""


class ImuSendError(SafecobotError, OSError):
    """An IMU sample could not be sent for a lasting reason (closed sender, unusable address);
    transient network failures are counted instead of raised."""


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


__all__ = [
    "SafecobotError",
    "InputError",
    "InputShapeError",
    "InputTypeError",
    "InputValueError",
    "NonFiniteError",
    "JointLimitError",
    "ScanValueError",
    "ModelError",
    "InertiaError",
    "ConfigurationError",
    "FileFormatError",
    "ProgramFileError",
    "SingularityError",
    "ConvergenceError",
    "UnreachablePoseError",
    "InfeasiblePathError",
    "ProtocolError",
    "FramingError",
    "TelegramError",
    "ImuStreamError",
    "DeviceError",
    "SopasError",
    "DeviceConnectionError",
    "ConnectionClosedError",
    "DeviceTimeoutError",
    "StaleScanError",
    "StaleSampleError",
    "StaleFeedbackError",
    "ImuSendError",
    "KstError",
    "KstNakError",
    "KstStateError",
    "KstReplyError",
]
