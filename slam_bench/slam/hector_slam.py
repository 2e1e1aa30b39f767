"""hectorSLAM's 2D mapping (Kohlbrecher et al. 2011) as a SlamCore.

A pyramid of log-odds occupancy grids (level i has 2^i times the cell size of level 0);
each scan is matched by Gauss-Newton from the coarsest level to the finest, starting from
the previous pose (or the odometry prediction when use_odometry is true, an addition to the
paper, which needs no odometry), and the maps are updated only after the pose moved enough
since the last update. Defaults are hector_mapping's: 3 levels, update factors 0.9 / 0.4,
update thresholds 0.4 m / 0.9 rad, laser range 0.4-30 m, 3 iterations on coarse levels and 5
on the finest; resolution 5 cm is the benchmark's common value (hector's default is 2.5 cm).

Large motion between scans (an addition; `motion_sweep`; why and the figures:
docs/slam/hector.md). Gauss-Newton converges only from a pose within its basin, and an old
~1 Hz log's odometry prior can lie outside it at sharp turns, where the map, updated at every
such scan, takes the error in; more levels or iterations did not fix it, and a check that keeps
the prior would not have fired. So the odometry increment bounds its own error
(motion_window.OdometryErrorModel, 0.15 m/m; 0.25 rad/rad + 0.1 rad/m), and the pose with the
lowest residual on the coarsest level in that window (0.1 m, 1.4 deg steps) starts
Gauss-Newton; position is swept as well as heading, as a heading-only sweep was not enough. At
40 Hz the window is narrower than one step and nothing changes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slam_bench.core.geometry import as_array, as_pose, compose, inverse, relative, wrap_angle
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.base import SlamCore
from slam_bench.slam.core_params import CoreParams, build_params, defaults_of
from slam_bench.slam.hector_kernels import gauss_newton, pose_sweep
from slam_bench.slam.mapper import LogOddsMapper
from slam_bench.slam.motion_window import OdometryErrorModel, sweep_offsets
from slam_bench.slam.scan_points import split_beams


class HectorParams(CoreParams):
    """hector_slam's parameters, hector_mapping's defaults (config/hector_slam.yaml)."""

    resolution: float = 0.05  # m, finest level (hector_mapping map_resolution 0.025)
    levels: int = 3  # hector_mapping map_multi_res_levels
    update_factor_occupied: float = 0.9  # probability, hector_mapping
    update_factor_free: float = 0.4  # probability, hector_mapping
    map_update_distance_thresh: float = 0.4  # m, hector_mapping
    map_update_angle_thresh: float = 0.9  # rad, hector_mapping
    laser_min_dist: float = 0.4  # m, hector_mapping
    laser_max_dist: float = 30.0  # m, hector_mapping
    iterations_coarse: int = 3  # Gauss-Newton iterations on every level but the finest (hector)
    iterations_fine: int = 5  # on the finest level (hector)
    max_dtheta: float = 0.2  # rad, clamp of one heading step (hector)
    use_odometry: bool = True  # odometry as the initial guess; false = pure scan matching
    # Large motion between scans (module docstring): the pose that starts Gauss-Newton is
    # the best of a sweep, on the coarsest level, of the window the odometry error of this
    # step spans (motion_window.OdometryErrorModel); skipped when the window is narrower
    # than one step (40 Hz scans). Needs use_odometry (the window comes from its increment).
    motion_sweep: bool = True
    odom_error_xy_per_m: float = 0.15  # m of prior position error per m driven
    odom_error_yaw_per_rad: float = 0.25  # rad of prior heading error per rad turned
    odom_error_yaw_per_m: float = 0.1  # rad of prior heading error per m driven
    sweep_step_xy: float = 0.1  # m, half a cell of the coarsest level (3 levels at 5 cm)
    sweep_step_yaw: float = 0.025  # rad (1.4 deg): moves a hit 8 m away by one coarsest cell
    initial_size_m: float = 20.0


DEFAULTS: dict[str, Any] = defaults_of(HectorParams)


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


class HectorSlam(SlamCore):
    """SlamCore: process(scan, odom) -> base pose in the map frame."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(HectorParams, "hector_slam", params, kwargs)
        self.params = p
        self.laser_pose = as_array(p.laser_pose)
        l_occ = _logit(p.update_factor_occupied)
        l_free = _logit(p.update_factor_free)
        self.maps = [
            LogOddsMapper(
                resolution=p.resolution * 2**i,
                l_occ=l_occ,
                l_free=l_free,
                # hector bounds only the occupied side, at 50; the free side likewise here
                l_min=-50.0,
                l_max=50.0,
                max_range=None,
                initial_size_m=p.initial_size_m,
                grow_margin_m=5.0 * 2**i,
            )
            for i in range(p.levels)
        ]
        self.pose: np.ndarray | None = None  # base in map
        self.last_odom: np.ndarray | None = None
        self.last_update_laser: np.ndarray | None = None
        self.last_residual = float("nan")
        self.map_updates = 0
        self.odom_error = OdometryErrorModel(
            p.odom_error_xy_per_m,
            p.odom_error_yaw_per_rad,
            p.odom_error_yaw_per_m,
        )
        self.swept = 0  # scans whose heading prior came from a sweep (large motion)

    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        beams = split_beams(scan, self.params.laser_min_dist, self.params.laser_max_dist)
        odom_a = as_array(odom) if odom is not None else None
        if self.pose is None:
            self.pose = odom_a.copy() if odom_a is not None else np.zeros(3)
            laser = compose(self.pose, self.laser_pose)
            self._update_maps(laser, beams.hits)
        else:
            pred = self.pose
            increment = None
            if self.params.use_odometry and odom_a is not None and self.last_odom is not None:
                increment = relative(self.last_odom, odom_a)
                pred = compose(self.pose, increment)
            laser = compose(pred, self.laser_pose)
            if len(beams.hits) >= 3:
                laser = self._match(laser, np.ascontiguousarray(beams.hits), increment)
            self.pose = compose(laser, inverse(self.laser_pose))
            assert self.last_update_laser is not None
            moved = relative(self.last_update_laser, laser)
            if (
                math.hypot(moved[0], moved[1]) > float(self.params.map_update_distance_thresh)
                or abs(moved[2]) > self.params.map_update_angle_thresh
            ):
                self._update_maps(laser, beams.hits)
        if odom_a is not None:
            self.last_odom = odom_a
        return as_pose(self.pose)

    def occupancy_grid(self) -> OccupancyGrid:
        return self.maps[0].to_occupancy_grid()

    def _match(
        self, laser: np.ndarray, hits: np.ndarray, increment: np.ndarray | None = None
    ) -> np.ndarray:
        x, y, th = float(laser[0]), float(laser[1]), float(laser[2])
        if increment is not None and self.params.motion_sweep:
            w_xy, w_yaw = self.odom_error.window(increment)
            dxy = sweep_offsets(w_xy, self.params.sweep_step_xy)
            dth = sweep_offsets(w_yaw, self.params.sweep_step_yaw)
            if len(dxy) > 1 or len(dth) > 1:
                m = self.maps[-1]
                x, y, th, _ = pose_sweep(
                    m.logodds, m.origin_x, m.origin_y, m.resolution, hits, x, y, th, dxy, dth
                )
                self.swept += 1
        for level in range(len(self.maps) - 1, -1, -1):
            m = self.maps[level]
            iters = self.params.iterations_fine if level == 0 else self.params.iterations_coarse
            x, y, th, self.last_residual = gauss_newton(
                m.logodds,
                m.origin_x,
                m.origin_y,
                m.resolution,
                hits,
                x,
                y,
                th,
                iters,
                self.params.max_dtheta,
            )
        return np.array([x, y, float(wrap_angle(th))])

    def _update_maps(self, laser: np.ndarray, hits: np.ndarray) -> None:
        if len(hits) == 0:
            return
        is_hit = np.ones(len(hits), dtype=np.bool_)
        for m in self.maps:
            m.integrate_points(laser, hits, is_hit)
        self.last_update_laser = laser.copy()
        self.map_updates += 1
