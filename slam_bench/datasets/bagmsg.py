"""Deserialised bag messages -> core types, for ROS 1 and ROS 2 alike.

rosbags gives both ROS versions the same shape (header.stamp.sec/nanosec, numpy arrays for
float32[]), so one converter per message type serves every bag reader.

MultiEchoLaserScan: the FIRST echo of each beam is kept (the nearest return, what
Cartographer's own 2D pipeline takes first); a beam with no echo becomes NaN (no return).
Intensities are dropped: no metric here uses them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from slam_bench.core.geometry import quaternion_to_yaw
from slam_bench.core.types import LaserScan, OdomSample, Trajectory
from slam_bench.datasets.tfchain import norm_frame, stamp_seconds

LASER_SCAN = "sensor_msgs/msg/LaserScan"
MULTI_ECHO = "sensor_msgs/msg/MultiEchoLaserScan"
LASER_TYPES = (LASER_SCAN, MULTI_ECHO)
ODOMETRY = "nav_msgs/msg/Odometry"
PATH = "nav_msgs/msg/Path"
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")


def yaw_of(q: Any) -> float:
    return quaternion_to_yaw(q.x, q.y, q.z, q.w)


def first_echoes(msg: Any) -> np.ndarray:
    """float32 ranges from a MultiEchoLaserScan: echo 0 of each beam, NaN where none."""
    return np.array(
        [e.echoes[0] if len(e.echoes) else np.nan for e in msg.ranges], dtype=np.float32
    )


def to_scan(msg: Any, msgtype: str, stamp: float | None, max_range: float | None) -> LaserScan:
    """A LaserScan from a LaserScan or MultiEchoLaserScan message.

    `stamp` replaces the header stamp when given (bags whose headers carry no time);
    `max_range` replaces range_max when given (the caller's override).
    """
    if msgtype == MULTI_ECHO:
        fast = getattr(msg, "first_echo", None)  # fast_ros1 already kept echo 0
        ranges = fast if fast is not None else first_echoes(msg)
    else:
        ranges = np.asarray(msg.ranges, dtype=np.float32)
    return LaserScan(
        stamp=stamp_seconds(msg.header.stamp) if stamp is None else stamp,
        ranges=ranges,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        range_min=float(msg.range_min),
        range_max=float(msg.range_max) if max_range is None else float(max_range),
        frame_id=norm_frame(msg.header.frame_id) or "laser",
    )


def to_odom(msg: Any) -> OdomSample:
    """Planar pose of a nav_msgs/Odometry (its twist and covariance are not used)."""
    p = msg.pose.pose
    return OdomSample(
        stamp_seconds(msg.header.stamp),
        float(p.position.x),
        float(p.position.y),
        yaw_of(p.orientation),
    )


def path_to_trajectory(msg: Any) -> Trajectory:
    """The poses of a nav_msgs/Path, in message order, each at its own header stamp."""
    poses = msg.poses
    stamps = np.array([stamp_seconds(p.header.stamp) for p in poses], dtype=np.float64)
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in poses], dtype=np.float64)
    yaw = np.array([yaw_of(p.pose.orientation) for p in poses], dtype=np.float64)
    return Trajectory(stamps, xy.reshape(-1, 2), yaw)
