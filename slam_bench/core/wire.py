"""Values as a node receives them after a trip through ROS messages: stamps as
builtin_interfaces/Time (sec, nanosec), sensor_msgs/LaserScan's float fields as float32, a
planar yaw as a quaternion.

Kept in one place so the bag writers, the player and the nodes convert alike, and so an offline
replay of a core (benchmarks, tests) can feed it exactly what the node would get: on a log like
intel-raw-part, hector's result changes with the float32 rounding of the beam angles alone.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator

import numpy as np

from slam_bench.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from slam_bench.core.types import LaserScan, OdomSample

NS_PER_S = 1_000_000_000


def split_stamp(stamp: float) -> tuple[int, int]:
    """(sec, nanosec) of float seconds without going through stamp * 1e9, whose float64
    rounding at Unix-epoch magnitudes is ~100 ns; this keeps the stamp to float precision."""
    sec = math.floor(stamp)
    nanosec = int(round((stamp - sec) * 1e9))
    if nanosec >= NS_PER_S:
        sec, nanosec = sec + 1, nanosec - NS_PER_S
    return int(sec), nanosec


def stamp_to_ns(stamp: float) -> int:
    """Integer nanoseconds of a stamp: the key it round-trips to through a message header."""
    sec, nanosec = split_stamp(stamp)
    return sec * NS_PER_S + nanosec


def header_ns(stamp: float) -> int:
    """The integer key a stamp round-trips to through a message header, which holds no time
    before the epoch: negative stamps become 0."""
    return max(0, stamp_to_ns(stamp))


def stamp_from_parts(sec: int, nanosec: int) -> float:
    """Float seconds of a header stamp."""
    return int(sec) + int(nanosec) * 1e-9


def ns_to_stamp(ns: int) -> float:
    """Float seconds of integer nanoseconds, rounded exactly as stamp_from_parts rounds."""
    return stamp_from_parts(ns // NS_PER_S, ns % NS_PER_S)


def stamp_as_received(stamp: float) -> float:
    return ns_to_stamp(header_ns(stamp))


def _f32(v: float) -> float:
    return float(np.float32(v))


def scan_as_received(scan: LaserScan) -> LaserScan:
    return dataclasses.replace(
        scan,
        stamp=stamp_as_received(scan.stamp),
        ranges=np.asarray(scan.ranges, dtype=np.float32),
        angle_min=_f32(scan.angle_min),
        angle_increment=_f32(scan.angle_increment),
        range_min=_f32(scan.range_min),
        range_max=_f32(scan.range_max),
    )


def odom_as_received(odom: OdomSample) -> OdomSample:
    qz, qw = yaw_to_quaternion(float(odom.yaw))
    return OdomSample(
        stamp_as_received(odom.stamp),
        float(odom.x),
        float(odom.y),
        quaternion_to_yaw(0.0, 0.0, qz, qw),
    )


def as_received(events: Iterable[LaserScan | OdomSample]) -> Iterator[LaserScan | OdomSample]:
    """A sequence's events as the SLAM node receives them from the player."""
    for ev in events:
        yield odom_as_received(ev) if isinstance(ev, OdomSample) else scan_as_received(ev)
