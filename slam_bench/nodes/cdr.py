"""Just enough CDR (the DDS wire format of ROS 2 messages) to skip rclpy's message objects on
the harness's hot paths: read a stamp and a planar pose out of a pose message or a TFMessage;
write the player's LaserScan, Odometry, TFMessage and Clock. Building and converting message
objects costs tens of µs per message in Python; these take a few (raw subscriptions deliver
bytes, Publisher.publish(bytes) sends them, and rclpy's serialization is plain classic CDR).

Classic CDR: a 4-byte encapsulation header (byte 1 odd = little endian), then the fields in
order, each aligned to its own size counted from the end of that header; a string is a uint32
length (with the NUL) and the bytes; a sequence is a uint32 count and the elements.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Iterator

import numpy as np

from slam_bench.core.geometry import quaternion_to_yaw, yaw_to_quaternion

_LE_HEADER = b"\x00\x01\x00\x00"
_SCAN_FIELDS = struct.Struct("<7f")  # angle_min .. range_max
_STAMP = struct.Struct("<iI")
_POSE = struct.Struct("<7d")  # position / translation, then the quaternion
_ODOM_TAIL = bytes(8 * (36 + 6 + 36))  # pose covariance, twist, twist covariance: zeros


def _order(raw: bytes) -> str:
    return "<" if raw[1] & 1 else ">"


def _align(off: int, size: int) -> int:
    rel = off - 4
    return off + (-rel % size)


def _skip_string(raw: bytes, off: int, order: str) -> int:
    off = _align(off, 4)
    (n,) = struct.unpack_from(order + "I", raw, off)
    return off + 4 + n


def _read_string(raw: bytes, off: int, order: str) -> tuple[str, int]:
    off = _align(off, 4)
    (n,) = struct.unpack_from(order + "I", raw, off)
    text = raw[off + 4 : off + 3 + n].decode("utf-8", "replace") if n else ""
    return text, off + 4 + n


def header_stamp_ns(raw: bytes) -> int:
    """Stamp of a message that starts with std_msgs/Header; -1 if the bytes are too short."""
    if len(raw) < 12:
        return -1
    sec, nsec = struct.unpack_from(_order(raw) + "iI", raw, 4)
    return sec * 1_000_000_000 + nsec


# Strings between the header stamp and the pose: frame_id, plus child_frame_id for Odometry.
_STRINGS_BEFORE_POSE = {"PoseStamped": 1, "PoseWithCovarianceStamped": 1, "Odometry": 2}


Quaternion = tuple[float, float, float, float]  # qx, qy, qz, qw as sent


def stamped_pose(raw: bytes, pose_type: str) -> tuple[int, float, float, float]:
    """(stamp ns, x, y, yaw) of a serialized PoseStamped, PoseWithCovarianceStamped or Odometry."""
    ns, _frame, x, y, q = pose_fields(raw, pose_type)
    return ns, x, y, quaternion_to_yaw(*q)


def pose_fields(raw: bytes, pose_type: str) -> tuple[int, str, float, float, Quaternion]:
    """(stamp ns, header frame_id, x, y, quaternion) of a serialized pose message: what the
    checks of core/slam_output.py need before the yaw is taken."""
    order = _order(raw)
    frame, off = _read_string(raw, 12, order)
    for _ in range(_STRINGS_BEFORE_POSE[pose_type] - 1):
        off = _skip_string(raw, off, order)
    off = _align(off, 8)
    x, y, _z, qx, qy, qz, qw = struct.unpack_from(order + "7d", raw, off)
    return header_stamp_ns(raw), frame, x, y, (qx, qy, qz, qw)


def transforms(raw: bytes) -> Iterator[tuple[int, str, str, float, float, float]]:
    """(stamp ns, parent frame, child frame, x, y, yaw) of each transform of a TFMessage."""
    for ns, parent, child, x, y, q in transform_fields(raw):
        yield ns, parent, child, x, y, quaternion_to_yaw(*q)


def transform_fields(raw: bytes) -> Iterator[tuple[int, str, str, float, float, Quaternion]]:
    """(stamp ns, parent frame, child frame, x, y, quaternion) of each transform."""
    order = _order(raw)
    (count,) = struct.unpack_from(order + "I", raw, 4)
    off = 8
    for _ in range(count):
        off = _align(off, 4)
        sec, nsec = struct.unpack_from(order + "iI", raw, off)
        parent, off = _read_string(raw, off + 8, order)
        child, off = _read_string(raw, off, order)
        off = _align(off, 8)
        x, y, _z, qx, qy, qz, qw = struct.unpack_from(order + "7d", raw, off)
        off += 56
        yield sec * 1_000_000_000 + nsec, parent, child, x, y, (qx, qy, qz, qw)


class GridHeader:
    """A serialized nav_msgs/OccupancyGrid read up to its data, which stays in the bytes (a
    map's size is checked before anything copies its cells)."""

    __slots__ = (
        "stamp_ns",
        "frame",
        "resolution",
        "width",
        "height",
        "origin",
        "cells",
        "_raw",
        "_data_at",
    )

    def __init__(self, raw: bytes) -> None:
        order = _order(raw)
        self._raw = raw
        self.stamp_ns = header_stamp_ns(raw)
        self.frame, off = _read_string(raw, 12, order)
        off = _align(off, 4) + 8  # info.map_load_time
        self.resolution, self.width, self.height = struct.unpack_from(order + "fII", raw, off)
        off = _align(off + 12, 8)
        x, y, _z, qx, qy, qz, qw = struct.unpack_from(order + "7d", raw, off)
        self.origin: tuple[float, float, Quaternion] = (x, y, (qx, qy, qz, qw))
        off = _align(off + 56, 4)
        (self.cells,) = struct.unpack_from(order + "I", raw, off)
        self._data_at = off + 4

    def data(self) -> np.ndarray:
        """The cells, int8, flat, read-only (a view of the message's bytes)."""
        return np.frombuffer(self._raw, dtype=np.int8, count=self.cells, offset=self._data_at)


@functools.lru_cache(maxsize=64)
def _strings(rel: int, texts: tuple[str, ...], align: int) -> bytes:
    """CDR strings written from offset `rel` (after the encapsulation header), then the padding
    up to `align`: constant per run (frame names), so built once."""
    out = bytearray()
    for text in texts:
        out += b"\x00" * (-(rel + len(out)) % 4)
        data = text.encode("utf-8") + b"\x00"
        out += struct.pack("<I", len(data)) + data
    out += b"\x00" * (-(rel + len(out)) % align)
    return bytes(out)


def _stamp(ns: int) -> bytes:
    return _STAMP.pack(ns // 1_000_000_000, ns % 1_000_000_000)


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    return _LE_HEADER + _stamp(stamp_ns)


def odometry(
    stamp_ns: int, frame_id: str, child_frame_id: str, x: float, y: float, yaw: float
) -> bytes:
    """nav_msgs/Odometry with a planar pose, zero covariances and zero twist."""
    return b"".join(
        (
            _LE_HEADER,
            _stamp(stamp_ns),
            _strings(8, (frame_id, child_frame_id), 8),
            _POSE.pack(x, y, 0.0, 0.0, 0.0, *yaw_to_quaternion(yaw)),
            _ODOM_TAIL,
        )
    )


def tf_message(stamp_ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> bytes:
    """tf2_msgs/TFMessage holding one planar transform parent -> child."""
    return b"".join(
        (
            _LE_HEADER,
            b"\x01\x00\x00\x00",
            _stamp(stamp_ns),
            _strings(12, (parent, child), 8),
            _POSE.pack(x, y, 0.0, 0.0, 0.0, *yaw_to_quaternion(yaw)),
        )
    )


def laser_scan(
    stamp_ns: int,
    frame_id: str,
    angle_min: float,
    angle_max: float,
    angle_increment: float,
    range_min: float,
    range_max: float,
    ranges: np.ndarray,
) -> bytes:
    """sensor_msgs/LaserScan (no intensities, zero time_increment and scan_time): the fixed
    fields packed, the ranges copied as float32 bytes."""
    data = np.ascontiguousarray(ranges, dtype="<f4")
    return b"".join(
        (
            _LE_HEADER,
            _stamp(stamp_ns),
            _strings(8, (frame_id,), 4),
            _SCAN_FIELDS.pack(
                angle_min, angle_max, angle_increment, 0.0, 0.0, range_min, range_max
            ),
            struct.pack("<I", len(data)),
            data.tobytes(),
            b"\x00\x00\x00\x00",
        )
    )
