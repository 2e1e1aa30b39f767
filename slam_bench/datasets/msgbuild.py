"""Build ROS messages (ROS 1 or ROS 2 shapes) from core types, for the bag writers.

The two shapes differ only in std_msgs/Header.seq (ROS 1). Stamps are integer nanoseconds
(core/wire.py makes them from float seconds without float rounding), so a writer that has
nanoseconds (the synthetic generator) and one that has float stamps write the same header.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from slam_bench.core.geometry import yaw_to_quaternion
from slam_bench.core.types import LaserScan
from slam_bench.core.wire import NS_PER_S, stamp_to_ns


class Msgs:
    """Message builders over one typestore (ROS 1 or ROS 2: the shapes differ only in seq)."""

    def __init__(self, store: Any, ros1: bool) -> None:
        self.t = store.types
        self.ros1 = ros1
        self.seq = 0

    def time(self, ns: int) -> Any:
        sec, nanosec = divmod(int(ns), NS_PER_S)
        return self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def header(self, ns: int, frame: str) -> Any:
        self.seq += 1
        kw = {"seq": self.seq} if self.ros1 else {}
        return self.t["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame, **kw)

    def pose(self, x: float, y: float, yaw: float) -> Any:
        t = self.t
        return t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=self._quaternion(yaw),
        )

    def _quaternion(self, yaw: float) -> Any:
        qz, qw = yaw_to_quaternion(float(yaw))
        return self.t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=qz, w=qw)

    def transform(self, ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
        t = self.t
        return t["geometry_msgs/msg/TransformStamped"](
            header=self.header(ns, parent),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=0.0),
                rotation=self._quaternion(yaw),
            ),
        )

    def tf(self, transforms: list[Any], msgtype: str = "tf2_msgs/msg/TFMessage") -> Any:
        return self.t[msgtype](transforms=transforms)

    def scan(self, s: LaserScan, frame: str, ns: int, scan_time: float = 0.0) -> Any:
        return self.t["sensor_msgs/msg/LaserScan"](
            header=self.header(ns, frame),
            angle_min=s.angle_min,
            angle_max=s.angle_max,
            angle_increment=s.angle_increment,
            time_increment=0.0,
            scan_time=scan_time,
            range_min=s.range_min,
            range_max=s.range_max,
            ranges=np.asarray(s.ranges, dtype=np.float32),
            intensities=np.zeros(0, dtype=np.float32),
        )

    def odometry(
        self,
        ns: int,
        x: float,
        y: float,
        yaw: float,
        parent: str,
        child: str,
        v: float = 0.0,
        w: float = 0.0,
    ) -> Any:
        """nav_msgs/Odometry of a planar pose; v, w: forward and turn rates (twist)."""
        t = self.t
        cov = np.zeros(36, dtype=np.float64)
        return t["nav_msgs/msg/Odometry"](
            header=self.header(ns, parent),
            child_frame_id=child,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](
                pose=self.pose(float(x), float(y), float(yaw)), covariance=cov
            ),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](
                twist=t["geometry_msgs/msg/Twist"](
                    linear=t["geometry_msgs/msg/Vector3"](x=float(v), y=0.0, z=0.0),
                    angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(w)),
                ),
                covariance=cov,
            ),
        )

    def path(self, stamps: Any, xy: Any, yaw: Any, frame: str) -> Any:
        """nav_msgs/Path, one PoseStamped per pose, stamped with the pose's own time."""
        t = self.t
        poses = [
            t["geometry_msgs/msg/PoseStamped"](
                header=self.header(stamp_to_ns(float(s)), frame),
                pose=self.pose(float(p[0]), float(p[1]), float(a)),
            )
            for s, p, a in zip(stamps, xy, yaw)
        ]
        return t["nav_msgs/msg/Path"](
            header=self.header(stamp_to_ns(float(stamps[0])), frame), poses=poses
        )
