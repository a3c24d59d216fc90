"""SICK TiM5xx laser scanners over Ethernet: the SOPAS CoLa A / CoLa B protocol, a client, a simulator.

* :mod:`.framing` - CoLa A / CoLa B frames and the incremental :class:`FrameSplitter`;
* :mod:`.codec` - parameter values in either dialect; :mod:`.sopas` - messages and error codes;
* :mod:`.scan`, :mod:`.parser`, :mod:`.builder` - the ``LMDscandata`` telegram and :class:`TimScan`;
* :mod:`.client` - :class:`TimClient` for a real device (192.168.0.1:2112) or the simulator;
* :mod:`.device`, :mod:`.server` - the simulated TiM5xx, :class:`TimServer`, fed by any scan source.

Angles follow ROS (SICK angle - 90 deg: -135 ... +135 deg, x forward, CCW); ranges are metres with
0 = no echo. The TiM5xx is a measuring device, **not a safety device**: nothing here may be used
as a protective function. See ``docs/sick-tim.md``.
"""

from .builder import build_lmdscandata
from .client import DEFAULT_HOST, DEFAULT_PORT, DeviceInfo, TimClient
from .device import SourceScan, TimDevice, TimIdentity
from .framing import Dialect, Frame, FrameSplitter, checksum, decode_frame, encode_frame, frame_cola_a, frame_cola_b
from .parser import parse_lmdscandata
from .scan import Encoder, ScanTime, TimScan
from .scancfg import ScanDataConfig
from .server import TimServer
from .sopas import SOPAS_ERRORS, Message, parse_message, sopas_error_name

__all__ = [
    "Dialect",
    "Frame",
    "FrameSplitter",
    "checksum",
    "encode_frame",
    "decode_frame",
    "frame_cola_a",
    "frame_cola_b",
    "Message",
    "parse_message",
    "SOPAS_ERRORS",
    "sopas_error_name",
    "TimScan",
    "ScanTime",
    "Encoder",
    "parse_lmdscandata",
    "build_lmdscandata",
    "ScanDataConfig",
    "TimClient",
    "DeviceInfo",
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "TimServer",
    "TimDevice",
    "TimIdentity",
    "SourceScan",
]
