"""The odometry baseline: no scan matching at all, the map built from dead reckoning.

Every benchmark needs the floor that a real SLAM must beat: its trajectory error is the
odometry drift, and its map shows how blurred walls get without correction. The map frame is
the odometry frame (map -> odom is the identity); with no odometry the pose stays where it
was last.
"""

from __future__ import annotations

from typing import Any

from slam_bench.core.geometry import as_array, as_pose, compose
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.base import SlamCore
from slam_bench.slam.core_params import CoreParams, build_params, defaults_of
from slam_bench.slam.mapper import LogOddsMapper


class OdomParams(CoreParams):
    """odom_slam's parameters (config/odom_slam.yaml)."""

    resolution: float = 0.05  # m per cell
    max_range: float = 0.0  # m; 0 = no-return beams clear nothing (the mapper's None)


DEFAULTS: dict[str, Any] = defaults_of(OdomParams)


class OdomSlam(SlamCore):
    """SlamCore: pose = odometry pose, map = log-odds mapping along it."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(OdomParams, "odom_slam", params, kwargs)
        self.params = p
        max_range = p.max_range
        self.mapper = LogOddsMapper(
            resolution=p.resolution, max_range=max_range if max_range > 0 else None
        )
        self.laser_pose = as_array(p.laser_pose)
        self.pose = Pose2D(0.0, 0.0, 0.0)
        self.stamp = 0.0

    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        if odom is not None:
            self.pose = odom
        self.stamp = scan.stamp
        laser_in_world = as_pose(compose(as_array(self.pose), self.laser_pose))
        self.mapper.integrate(laser_in_world, scan)
        return self.pose

    def occupancy_grid(self) -> OccupancyGrid:
        return self.mapper.to_occupancy_grid(self.stamp)
