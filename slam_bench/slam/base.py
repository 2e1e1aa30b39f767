"""The contract every built-in SLAM core follows, so one generic ROS node can wrap any of them.

A core sees the scan (ranges already in the laser frame, laser_pose applied by the core)
and the odometry pose of the base at the scan's stamp (None when the sequence has none),
and returns the pose of the base in the map frame. `occupancy_grid()` is called by the node
at its map publishing rate, not after every scan, so it may be expensive.
"""

from __future__ import annotations

from typing import Protocol

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D


class SlamCore(Protocol):
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D: ...

    def occupancy_grid(self) -> OccupancyGrid: ...
