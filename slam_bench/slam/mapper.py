"""Log-odds occupancy mapping from known poses (the odometry baseline's map, and each level
of hector's multi-resolution map).

Each ray marks the cells it crosses free and the cell of its hit occupied (Thrun et al.,
Probabilistic Robotics, inverse sensor model in log-odds form). Each cell is updated at most
once per scan, occupied taking precedence, so the many rays near the sensor do not saturate
the free cells in one scan. The grid grows, with a margin, whenever a scan reaches outside.
"""

from __future__ import annotations

import math

import numpy as np

from slam_bench.core.geometry import as_array
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.grid_growth import growth_padding
from slam_bench.slam.raycast import integrate_logodds, logodds_to_percent
from slam_bench.slam.scan_points import split_beams


class LogOddsMapper:
    """Occupancy grid in log-odds, growing on demand.

    l_occ / l_free: log-odds added at a hit / along a ray; l_min / l_max: clamping bounds
    (keep the map able to change its mind). max_range: cap for clearing along no-return
    beams and for trusting returns; None = no-return beams clear nothing.
    Public state (read by hector's matcher): `logodds` (float32, rows = y), `observed_scan`
    (int32, id of the last scan that touched a cell, -1 = never), `origin_x/origin_y`
    (world position of the corner of cell (0, 0)), `resolution`.
    """

    def __init__(
        self,
        resolution: float = 0.05,
        l_occ: float = 0.85,
        l_free: float = -0.4,
        l_min: float = -4.0,
        l_max: float = 4.0,
        max_range: float | None = None,
        initial_size_m: float = 20.0,
        grow_margin_m: float = 5.0,
    ) -> None:
        if resolution <= 0:
            raise ValueError("LogOddsMapper: resolution must be > 0")
        self.resolution = float(resolution)
        self.l_occ, self.l_free = float(l_occ), float(l_free)
        self.l_min, self.l_max = float(l_min), float(l_max)
        self.max_range = None if max_range is None else float(max_range)
        self.grow_margin_cells = max(1, int(math.ceil(grow_margin_m / self.resolution)))
        n = max(1, int(math.ceil(initial_size_m / self.resolution)))
        self.logodds = np.zeros((n, n), dtype=np.float32)
        self.observed_scan = np.full((n, n), -1, dtype=np.int32)
        self.origin_x = -0.5 * n * self.resolution
        self.origin_y = -0.5 * n * self.resolution
        self._scan_id = 0

    @property
    def shape(self) -> tuple[int, int]:
        h, w = self.logodds.shape
        return h, w

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Continuous cell coordinates (col, row) of world points (n, 2)."""
        xy = np.asarray(xy, dtype=np.float64)
        return np.stack(
            [
                (xy[..., 0] - self.origin_x) / self.resolution,
                (xy[..., 1] - self.origin_y) / self.resolution,
            ],
            axis=-1,
        )

    def ensure_contains(self, xy: np.ndarray) -> None:
        """Grow the grid (by whole cells, so old cells keep their world position) until
        every world point in `xy` (n, 2) lies inside with the margin."""
        pad = growth_padding(self.world_to_cell(xy), self.shape, self.grow_margin_cells)
        if pad is None:
            return
        (add_bottom, _), (add_left, _) = pad
        self.logodds = np.pad(self.logodds, pad, constant_values=0.0)
        self.observed_scan = np.pad(self.observed_scan, pad, constant_values=-1)
        self.origin_x -= add_left * self.resolution
        self.origin_y -= add_bottom * self.resolution

    def integrate(self, laser_pose: Pose2D, scan: LaserScan) -> None:
        """Integrate one scan taken from `laser_pose` (laser frame in the map frame)."""
        rays = split_beams(scan, max_range=self.max_range).rays(self.max_range)
        self.integrate_points(as_array(laser_pose), rays.ends, rays.is_hit)

    def integrate_points(
        self, laser_pose: np.ndarray, ends_laser: np.ndarray, is_hit: np.ndarray
    ) -> None:
        """Lower-level entry: ray ends in the laser frame (n, 2), True where a ray ends in
        a hit (False = clear the whole ray, mark nothing occupied)."""
        x, y, yaw = float(laser_pose[0]), float(laser_pose[1]), float(laser_pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        ends = np.asarray(ends_laser, dtype=np.float64).reshape(-1, 2)
        world = np.empty_like(ends)
        world[:, 0] = x + c * ends[:, 0] - s * ends[:, 1]
        world[:, 1] = y + s * ends[:, 0] + c * ends[:, 1]
        self.ensure_contains(np.vstack([world, [[x, y]]]))
        cells = self.world_to_cell(world)
        o = self.world_to_cell(np.array([[x, y]]))[0]
        integrate_logodds(
            self.logodds,
            self.observed_scan,
            self._scan_id,
            float(o[0]),
            float(o[1]),
            np.ascontiguousarray(cells[:, 0]),
            np.ascontiguousarray(cells[:, 1]),
            np.ascontiguousarray(is_hit, dtype=np.bool_),
            self.l_occ,
            self.l_free,
            self.l_min,
            self.l_max,
        )
        self._scan_id += 1

    def to_occupancy_grid(self, stamp: float = 0.0) -> OccupancyGrid:
        data = logodds_to_percent(self.logodds, self.observed_scan)
        return OccupancyGrid(
            data=data,
            resolution=self.resolution,
            origin_x=self.origin_x,
            origin_y=self.origin_y,
            stamp=stamp,
        )
