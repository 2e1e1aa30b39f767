"""Write the sequence as a ROS 1 bag in the MIT Stata layout (what Filatov et al. replayed).

Topics: /base_scan (sensor_msgs/LaserScan, frame base_laser_link), /tf (tf2_msgs/TFMessage:
odom_combined -> base_link at the odometry rate, base_link -> base_laser_link at 10 Hz) and
/base_odometry/odom (nav_msgs/Odometry). The type store is stata_bag's (ROS 1 Noetic plus
tf2_msgs registered from its message text), so the bag carries the definition like a real one.
Messages are written in stamp order (odometry and tf before a scan with the same stamp), with
the record time equal to the header stamp, so replaying by record time is replaying by stamp.
"""
from __future__ import annotations

import heapq
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys.store import Typestore

from slam_bench.core.geometry import yaw_to_quaternion
from slam_bench.datasets.stata_bag import ros1_typestore

SCAN_TOPIC = "/base_scan"
TF_TOPIC = "/tf"
ODOM_TOPIC = "/base_odometry/odom"
ODOM_FRAME = "odom_combined"
BASE_FRAME = "base_link"
LASER_FRAME = "base_laser_link"


@dataclass(frozen=True)
class ScanGeometry:
    angle_min: float
    angle_max: float
    angle_increment: float
    scan_time: float
    range_min: float
    range_max: float


def write_bag(path: Path, geometry: ScanGeometry, scans: Iterator[tuple[int, np.ndarray]],
              odom_ns: np.ndarray, odom_poses: np.ndarray, odom_vel: np.ndarray,
              laser_x: float, laser_tf_ns: np.ndarray) -> None:
    """Write a new bag at `path` (must not exist); `scans` yields (stamp ns, float32 ranges)."""
    store = ros1_typestore()
    msgs = _Messages(store, geometry, laser_x)
    with Writer(path) as writer:
        conns = {
            SCAN_TOPIC: writer.add_connection(SCAN_TOPIC, "sensor_msgs/msg/LaserScan",
                                              typestore=store),
            TF_TOPIC: writer.add_connection(TF_TOPIC, "tf2_msgs/msg/TFMessage", typestore=store),
            ODOM_TOPIC: writer.add_connection(ODOM_TOPIC, "nav_msgs/msg/Odometry",
                                              typestore=store),
        }

        def odom_events() -> Iterator[tuple[int, int, int, str, bytes]]:
            for j, ns in enumerate(odom_ns):
                ns = int(ns)
                yield ns, 0, j, TF_TOPIC, msgs.odom_tf(ns, odom_poses[j])
                yield ns, 1, j, ODOM_TOPIC, msgs.odometry(j, ns, odom_poses[j], odom_vel[j])

        def laser_tf_events() -> Iterator[tuple[int, int, int, str, bytes]]:
            for j, ns in enumerate(laser_tf_ns):
                yield int(ns), 2, j, TF_TOPIC, msgs.laser_tf(int(ns))

        def scan_events() -> Iterator[tuple[int, int, int, str, bytes]]:
            for k, (ns, ranges) in enumerate(scans):
                yield int(ns), 3, k, SCAN_TOPIC, msgs.scan(k, int(ns), ranges)

        for ns, _, _, topic, data in heapq.merge(odom_events(), laser_tf_events(), scan_events()):
            writer.write(conns[topic], ns, data)


class _Messages:
    """Serialised ROS 1 messages built from plain numbers."""

    def __init__(self, store: Typestore, geometry: ScanGeometry, laser_x: float) -> None:
        t = store.types
        self._store = store
        self._g = geometry
        self._laser_x = laser_x
        self.Time = t["builtin_interfaces/msg/Time"]
        self.Header = t["std_msgs/msg/Header"]
        self.LaserScan = t["sensor_msgs/msg/LaserScan"]
        self.TFMessage = t["tf2_msgs/msg/TFMessage"]
        self.TransformStamped = t["geometry_msgs/msg/TransformStamped"]
        self.Transform = t["geometry_msgs/msg/Transform"]
        self.Vector3 = t["geometry_msgs/msg/Vector3"]
        self.Quaternion = t["geometry_msgs/msg/Quaternion"]
        self.Point = t["geometry_msgs/msg/Point"]
        self.Pose = t["geometry_msgs/msg/Pose"]
        self.PoseWC = t["geometry_msgs/msg/PoseWithCovariance"]
        self.Twist = t["geometry_msgs/msg/Twist"]
        self.TwistWC = t["geometry_msgs/msg/TwistWithCovariance"]
        self.Odometry = t["nav_msgs/msg/Odometry"]
        self._zero_cov = np.zeros(36, dtype=np.float64)
        self._no_intensities = np.zeros(0, dtype=np.float32)
        self._tf_seq = 0

    def _header(self, seq: int, ns: int, frame: str):
        return self.Header(seq=seq, stamp=self.Time(sec=ns // 1_000_000_000,
                                                     nanosec=ns % 1_000_000_000), frame_id=frame)

    def _ser(self, msg, msgtype: str) -> bytes:
        return bytes(self._store.serialize_ros1(msg, msgtype))

    def _quat(self, yaw: float):
        qz, qw = yaw_to_quaternion(float(yaw))
        return self.Quaternion(x=0.0, y=0.0, z=qz, w=qw)

    def _tf(self, ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> bytes:
        self._tf_seq += 1
        ts = self.TransformStamped(
            header=self._header(self._tf_seq, ns, parent), child_frame_id=child,
            transform=self.Transform(translation=self.Vector3(x=float(x), y=float(y), z=0.0),
                                     rotation=self._quat(yaw)))
        return self._ser(self.TFMessage(transforms=[ts]), "tf2_msgs/msg/TFMessage")

    def odom_tf(self, ns: int, pose: np.ndarray) -> bytes:
        return self._tf(ns, ODOM_FRAME, BASE_FRAME, pose[0], pose[1], pose[2])

    def laser_tf(self, ns: int) -> bytes:
        return self._tf(ns, BASE_FRAME, LASER_FRAME, self._laser_x, 0.0, 0.0)

    def odometry(self, seq: int, ns: int, pose: np.ndarray, vel: np.ndarray) -> bytes:
        msg = self.Odometry(
            header=self._header(seq, ns, ODOM_FRAME), child_frame_id=BASE_FRAME,
            pose=self.PoseWC(pose=self.Pose(
                position=self.Point(x=float(pose[0]), y=float(pose[1]), z=0.0),
                orientation=self._quat(float(pose[2]))), covariance=self._zero_cov),
            twist=self.TwistWC(twist=self.Twist(
                linear=self.Vector3(x=float(vel[0]), y=0.0, z=0.0),
                angular=self.Vector3(x=0.0, y=0.0, z=float(vel[1]))), covariance=self._zero_cov))
        return self._ser(msg, "nav_msgs/msg/Odometry")

    def scan(self, seq: int, ns: int, ranges: np.ndarray) -> bytes:
        g = self._g
        msg = self.LaserScan(
            header=self._header(seq, ns, LASER_FRAME), angle_min=g.angle_min,
            angle_max=g.angle_max, angle_increment=g.angle_increment, time_increment=0.0,
            scan_time=g.scan_time, range_min=g.range_min, range_max=g.range_max,
            ranges=np.ascontiguousarray(ranges, dtype=np.float32),
            intensities=self._no_intensities)
        return self._ser(msg, "sensor_msgs/msg/LaserScan")
