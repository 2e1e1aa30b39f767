"""Fast decoding of the ROS 1 messages a replay reads most: LaserScan, Odometry,
MultiEchoLaserScan (first echo only) and TFMessage, straight from the wire layout.

Why: rosbags' generic deserializer builds every nested message and array of a message.
For a MultiEchoLaserScan that is one LaserEcho object and one numpy array per beam (~7 ms per
1079-beam scan, 97 scans/s); for the LaserScan and the Odometry of every replay it is ~37 us a
message (a Header, a Time, six nested poses and vectors, two covariances), half of what the
player spent reading a bag. These read only the fields bagmsg.to_scan and bagmsg.to_odom use
(the same attribute paths as rosbags' objects), in 3-6 us. TFMessage is here less for its own
speed than for what it spares: opening a bag probes /tf for the laser's pose, and rosbags
needs the whole ROS 1 typestore for that, ~85 ms of CPU to build in every player. A decoder
is used only when the connection's md5sum is the standard one (so the layout is known);
anything else goes through rosbags. A payload that does not fit the layout, or has bytes left
over, raises struct.error or ValueError, as rosbags does (bag_source.py turns either into an
InputError). test/datasets/test_fast_ros1.py checks them against rosbags' decoding.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

MULTI_ECHO_MD5 = "6fefb0c6da89d7c8abe4b339f5c2f8fb"
LASER_SCAN_MD5 = "90c7ef2dc6895d81024acba2ac42f369"
ODOMETRY_MD5 = "cd5e73d190d741a2f92e81eda573aca7"
TF_MESSAGE_MD5 = "94810edda583a504dfda3829e70d7eec"  # tf2_msgs/TFMessage and tf/tfMessage

_U32 = struct.Struct("<I")
_HEAD = struct.Struct("<III")  # seq, stamp sec, stamp nsec
_FLOATS = struct.Struct("<7f")  # angle_min .. range_max
_POSE = struct.Struct("<7d")  # position x y z, orientation x y z w (a Transform's too)
_ODOM_TAIL = 8 * 36 + 8 * 6 + 8 * 36  # pose covariance, twist, twist covariance


def _string(buf: memoryview, pos: int, name: str, errors: str = "strict") -> tuple[str, int]:
    """A string (uint32 length, then UTF-8 bytes) at pos, and the offset after it; `errors`:
    how its UTF-8 is decoded."""
    (n,) = _U32.unpack_from(buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise ValueError(f"{name} runs past the end of the message")
    return bytes(buf[pos + 4 : end]).decode("utf-8", errors), end


def _header(buf: memoryview, errors: str = "strict") -> tuple[SimpleNamespace, int]:
    """std_msgs/Header (seq, stamp, frame_id) and the offset after it; `errors`: how the
    frame_id's UTF-8 is decoded."""
    _seq, sec, nsec = _HEAD.unpack_from(buf, 0)
    frame, end = _string(buf, 12, "frame_id", errors)
    return SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nsec), frame_id=frame), end


def _float32s(buf: memoryview, pos: int) -> tuple[np.ndarray, int]:
    """A float32[] (uint32 count, then the values) at pos, and the offset after it."""
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    if pos + 4 * n > len(buf):
        raise ValueError("float32[] runs past the end of the message")
    return np.frombuffer(buf, dtype="<f4", count=n, offset=pos), pos + 4 * n


def _check_end(buf: memoryview, pos: int, what: str) -> None:
    if pos != len(buf):
        raise ValueError(f"{what}: {len(buf) - pos} bytes after the last field")


def decode_ros1_laser_scan(raw: bytes | memoryview) -> SimpleNamespace:
    """The fields of a sensor_msgs/LaserScan that bagmsg.to_scan reads (intensities dropped)."""
    buf = memoryview(raw)
    header, pos = _header(buf)
    a_min, a_max, a_inc, t_inc, scan_t, r_min, r_max = _FLOATS.unpack_from(buf, pos)
    ranges, pos = _float32s(buf, pos + _FLOATS.size)
    _intensities, pos = _float32s(buf, pos)
    _check_end(buf, pos, "LaserScan")
    return SimpleNamespace(
        header=header,
        angle_min=a_min,
        angle_max=a_max,
        angle_increment=a_inc,
        time_increment=t_inc,
        scan_time=scan_t,
        range_min=r_min,
        range_max=r_max,
        ranges=ranges,
    )


def decode_ros1_odometry(raw: bytes | memoryview) -> SimpleNamespace:
    """The header, child frame and pose of a nav_msgs/Odometry (what bagmsg.to_odom reads)."""
    buf = memoryview(raw)
    header, pos = _header(buf)
    child, pos = _string(buf, pos, "child_frame_id")
    px, py, pz, qx, qy, qz, qw = _POSE.unpack_from(buf, pos)
    _check_end(buf, pos + _POSE.size + _ODOM_TAIL, "Odometry")
    pose = SimpleNamespace(
        position=SimpleNamespace(x=px, y=py, z=pz),
        orientation=SimpleNamespace(x=qx, y=qy, z=qz, w=qw),
    )
    return SimpleNamespace(header=header, child_frame_id=child, pose=SimpleNamespace(pose=pose))


def decode_ros1_tf_message(raw: bytes | memoryview) -> SimpleNamespace:
    """Every TransformStamped of a TFMessage: header, child frame, translation and rotation
    (what tfchain reads)."""
    buf = memoryview(raw)
    (n,) = _U32.unpack_from(buf, 0)
    pos, transforms = 4, []
    for _ in range(n):
        _seq, sec, nsec = _HEAD.unpack_from(buf, pos)
        frame, pos = _string(buf, pos + _HEAD.size, "frame_id")
        child, pos = _string(buf, pos, "child_frame_id")
        tx, ty, tz, qx, qy, qz, qw = _POSE.unpack_from(buf, pos)
        pos += _POSE.size
        header = SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nsec), frame_id=frame)
        transform = SimpleNamespace(
            translation=SimpleNamespace(x=tx, y=ty, z=tz),
            rotation=SimpleNamespace(x=qx, y=qy, z=qz, w=qw),
        )
        transforms.append(SimpleNamespace(header=header, child_frame_id=child, transform=transform))
    _check_end(buf, pos, "TFMessage")
    return SimpleNamespace(transforms=transforms)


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
    header, pos = _header(buf, errors="replace")  # as this decoder always read it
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
    return FirstEchoScan(header, a_min, a_inc, r_min, r_max, first)


# (message type, md5sum) -> decoder of the raw ROS 1 payload
FAST_DECODERS = {
    ("sensor_msgs/msg/LaserScan", LASER_SCAN_MD5): decode_ros1_laser_scan,
    ("nav_msgs/msg/Odometry", ODOMETRY_MD5): decode_ros1_odometry,
    ("sensor_msgs/msg/MultiEchoLaserScan", MULTI_ECHO_MD5): decode_ros1_first_echo,
    ("tf2_msgs/msg/TFMessage", TF_MESSAGE_MD5): decode_ros1_tf_message,
    ("tf/msg/tfMessage", TF_MESSAGE_MD5): decode_ros1_tf_message,
}
