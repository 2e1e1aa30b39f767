"""The contract every built-in SLAM core follows, so one generic ROS node can wrap any of them.

A core sees the scan (ranges already in the laser frame, laser_pose applied by the core)
and the odometry pose of the base at the scan's stamp (None when the sequence has none),
and returns the pose of the base in the map frame. `occupancy_grid()` is called by the node
at its map publishing rate, not after every scan, so it may be expensive.

The other methods are optional capabilities: a core subclasses SlamCore to inherit their
defaults (nothing to offer) and overrides the ones it offers; its registry entry
(slam/registry.py, Offers) says which, and the node publishes or calls only those.
"""

from __future__ import annotations

from typing import Protocol

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D


class SlamCore(Protocol):
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D: ...

    def occupancy_grid(self) -> OccupancyGrid: ...

    def finish(self) -> None:
        """Work to complete once the last scan is in (a graph SLAM's final optimisation)."""
        return None

    def final_trajectory(self) -> list[Pose2D]:
        """After finish(): one pose per processed scan, in the order processed, as the core
        sees them at the end; empty where the core offers none."""
        return []

    def map_to_odom(self) -> Pose2D | None:
        """map -> odom after the latest scan (for /tf), None while unknown or not offered."""
        return None

    def close(self) -> None:
        """Release what the core holds (a worker thread)."""
        return None
