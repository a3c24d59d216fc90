"""IMU orientation stream over UDP: wire format, sender and receiver (``docs/imu-stream.md``).

One datagram per sample (optionally one per instant of several sensors), little-endian, with a
magic/version header, the sensor's id and name, a per-sensor uint32 sequence number, the sensor
time and the send time, the orientation as named (w, x, y, z) float64 fields, its reference-frame
tag and optional accelerometer [m/s^2] and gyro [rad/s] channels.

>>> from safecobot.interfaces.imu import ImuReceiver, ImuSender
>>> with ImuReceiver(port=0) as rx, ImuSender("127.0.0.1", rx.port) as tx:
...     tx.send_sample("chest", (1.0, 0.0, 0.0, 0.0), 0.0)
...     rx.wait(1.0)[0].sample.name
True
'chest'

UDP delivers nothing for certain: the receiver counts lost, reordered and repeated samples and
tells how old each sensor's latest sample is. IMUs are not safety sensors.
"""

from .receiver import ImuReceiver, ReceivedSample, SensorStats
from .sender import Datagram, ImuSender
from .sequence import Arrival, SequenceTracker, sequence_delta
from .wire import (
    HEADER_SIZE,
    MAGIC,
    MAX_DATAGRAM_SIZE,
    NORM_TOL,
    RECORD_SIZE,
    THESIS_SENSOR_IDS,
    VERSION,
    Frame,
    ImuDatagram,
    ImuSample,
    canonical_quat_wxyz,
    decode_datagram,
    encode_datagram,
    encode_sample,
)

__all__ = [
    "ImuSender",
    "ImuReceiver",
    "ReceivedSample",
    "SensorStats",
    "Datagram",
    "ImuSample",
    "ImuDatagram",
    "Frame",
    "encode_sample",
    "encode_datagram",
    "decode_datagram",
    "canonical_quat_wxyz",
    "SequenceTracker",
    "Arrival",
    "sequence_delta",
    "THESIS_SENSOR_IDS",
    "MAGIC",
    "VERSION",
    "HEADER_SIZE",
    "RECORD_SIZE",
    "MAX_DATAGRAM_SIZE",
    "NORM_TOL",
]
