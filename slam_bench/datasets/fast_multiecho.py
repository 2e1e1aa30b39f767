"""Fast decoding of ROS 1 sensor_msgs/MultiEchoLaserScan, first echo only.

Why: rosbags' generic deserializer builds one LaserEcho object and one numpy array per beam
and echo list: ~7 ms per 1079-beam scan (97 scans/s), the reader's only slow path. This walks
the ROS 1 wire layout directly and keeps only what the Sequence needs. It is used only when
the connection's md5sum is the standard one (so the layout is known); anything else goes
through rosbags. test_readers checks it against rosbags' decoding.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

MULTI_ECHO_MD5 = "6fefb0c6da89d7c8abe4b339f5c2f8fb"

_U32 = struct.Struct("<I")
_HEAD = struct.Struct("<III")  # seq, stamp sec, stamp nsec
_FLOATS = struct.Struct("<7f")  # angle_min .. range_max


@dataclass(frozen=True)
class FirstEchoScan:
    """The fields of a MultiEchoLaserScan that bagmsg.to_scan reads, plus `first_echo`."""

    header: SimpleNamespace
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    first_echo: np.ndarray  # float32, NaN where a beam has no echo


def decode_ros1_first_echo(raw: bytes | memoryview) -> FirstEchoScan:
    """Raises struct.error / ValueError on a payload that does not fit the layout."""
    buf = memoryview(raw)
    _seq, sec, nsec = _HEAD.unpack_from(buf, 0)
    (flen,) = _U32.unpack_from(buf, 12)
    frame = bytes(buf[16 : 16 + flen]).decode("utf-8", "replace")
    pos = 16 + flen
    a_min, _a_max, a_inc, _t_inc, _scan_t, r_min, r_max = _FLOATS.unpack_from(buf, pos)
    pos += _FLOATS.size
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    first = np.full(n, np.nan, dtype=np.float32)
    u32, f32 = _U32.unpack_from, struct.Struct("<f").unpack_from
    for i in range(n):
        (k,) = u32(buf, pos)
        if k:
            first[i] = f32(buf, pos + 4)[0]
        pos += 4 + 4 * k
    if pos > len(buf):
        raise ValueError("MultiEchoLaserScan payload shorter than its echo counts")
    header = SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nsec), frame_id=frame)
    return FirstEchoScan(header, a_min, a_inc, r_min, r_max, first)
