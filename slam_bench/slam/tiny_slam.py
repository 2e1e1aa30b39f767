"""tinySLAM / CoreSLAM (Steux & El Hamzaoui, ICARCV 2010) as a SlamCore.

One grid of uint16 cells; each scan is matched by random-mutation hill climbing
("Monte-Carlo search") around the odometry prediction, scoring a pose by the mean map value
under the scan's hits, then integrated with the "hole" profile. No loop closure (the paper's
core loop). Defaults are the original's (CoreSLAM / its Python port BreezySLAM): hole
width 600 mm, sigma_xy 100 mm, sigma_theta 20 deg, 1000 search iterations; resolution 5 cm is
the benchmark's common resolution (the original used 1 cm cells). Deliberate departures, each
a parameter: map quality 20 instead of 50 (see DEFAULTS), bilinear map lookup in the
distance, and an early end of the search once the sigmas are sub-millimetre.

Large motion between scans (additions; `motion_sweep`, `trust_region`; why and the figures:
docs/slam/tiny.md). From a prior off by more than the hole's basin, as an old ~1 Hz log's
odometry is, the hill climbing does not reach the true pose, faint cells of a sparsely seen map
let a scan slide along a corridor, and hits over unknown cells score better than hits on known
free ones; a sanity check under the method's own score cannot catch any of these. So the method
keeps its cost and hill climbing and gets the start, the map and the region it assumes: the
odometry increment bounds its own error (motion_window.OdometryErrorModel, about 3 sigma:
0.15 m/m, 0.25 rad/rad + 0.1 rad/m); a window wider than 0.1 m or 5 deg is swept exhaustively
(0.1 m, 1 deg steps) for the lowest distance and the hill climbing starts there; such a scan is
blended with CoreSLAM's own quality 50; and a mutation leaving that window (or 3 initial
sigmas, 0.3 m / 60 deg, where wider) around the start fails. At 40 Hz no window is swept and
the region never binds, so the default synthetic sequence gives the same poses; narrower
windows are not swept (it hurt at 5 Hz).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slam_bench.core.geometry import as_array, as_pose, compose, inverse, relative, transform_points
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam import tiny_kernels as tk
from slam_bench.slam.base import SlamCore
from slam_bench.slam.core_params import CoreParams, build_params, defaults_of
from slam_bench.slam.grid_growth import growth_padding
from slam_bench.slam.motion_window import OdometryErrorModel, sweep_offsets
from slam_bench.slam.scan_points import Beams, split_beams


class TinyParams(CoreParams):
    """tiny_slam's parameters, CoreSLAM's defaults where it has them (config/tiny_slam.yaml)."""

    resolution: float = 0.05  # m per cell (benchmark-wide; CoreSLAM used 1 cm)
    hole_width: float = 0.6  # m, CoreSLAM TS_HOLE_WIDTH 600 mm
    # blend weight out of 256. CoreSLAM's TS_MAP_QUALITY is 50; with scans at
    # 40 Hz x 1040 beams it lets the map follow each scan's error; 20 does not
    # (docs/slam/tiny.md, "Map quality").
    quality: int = 20
    sigma_xy: float = 0.1  # m, CoreSLAM / BreezySLAM 100 mm
    sigma_theta: float = math.radians(20.0)  # rad, CoreSLAM / BreezySLAM 20 deg
    max_iterations: int = 1000  # mutations per scan, CoreSLAM / BreezySLAM 1000
    failures_to_halve: int = 50  # failed mutations in a row before both sigmas halve
    # m, stop the search once sigma_xy has halved below this; 0 = never (ours: with 50
    # failures per halving, 1000 mutations end at 1e-7 m, far below any use; 1 mm halves the
    # per-scan time at the same accuracy)
    min_sigma_xy: float = 0.001
    bilinear: bool = True  # interpolate the map in the distance (see tiny_kernels.scan_distance)
    # Large motion between scans (module docstring): an exhaustive sweep of the window the
    # odometry error of this step spans (motion_window.OdometryErrorModel) picks the start of
    # the hill climbing; skipped when the window is narrower than one step (40 Hz scans).
    motion_sweep: bool = True
    odom_error_xy_per_m: float = 0.15  # m of prior position error per m driven
    odom_error_yaw_per_rad: float = 0.25  # rad of prior heading error per rad turned
    odom_error_yaw_per_m: float = 0.1  # rad of prior heading error per m driven
    sweep_step_xy: float = 0.1  # m, a third of the hole's half width (the distance's basin)
    sweep_step_yaw: float = math.radians(1.0)  # rad, moves a hit 10 m away by 17 cm
    # sweep only windows wider than these (either): narrower ones the hill climbing covers
    # itself (sigma_theta starts at 20 deg), and sweeping them hurt (intel-raw-part, 5 Hz:
    # 1-2 deg windows on 569 scans, relation error 0.074 -> 0.14 m at seed 0)
    sweep_min_xy: float = 0.1  # m
    sweep_min_yaw: float = math.radians(5.0)  # rad
    # blend weight of a scan whose search was swept (large motion): CoreSLAM's own 50. The
    # 20 above is for 40 Hz scans, where every cell is blended dozens of times per metre; at
    # ~1 Hz a cell is seen by a few scans only and 20 leaves the map too faint to match on.
    quality_large_motion: int = 50
    # keep the hill climbing within the odometry-error window around the prior, or within
    # 3 initial sigmas where that is wider: the distance rewards hits over unknown cells
    # (32768) over hits on known free ones (65500), so on a faint map a scan can climb to a
    # pose far off (intel, seed 1: a 23 deg turn in place ended 170 deg off)
    trust_region: bool = True
    min_range: float = 0.0  # m, beams shorter than this are ignored
    max_range: float = 0.0  # m, cap for trusting returns and clearing no-return beams; 0 = off
    initial_size_m: float = 20.0
    grow_margin_m: float = 5.0
    seed: int = 0


DEFAULTS: dict[str, Any] = defaults_of(TinyParams)


class TinySlam(SlamCore):
    """SlamCore: process(scan, odom) -> base pose in the map frame."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(TinyParams, "tiny_slam", params, kwargs)
        self.params = p
        self.resolution = p.resolution
        self.inv_res = 1.0 / self.resolution
        self.laser_pose = as_array(p.laser_pose)
        self.max_range = p.max_range if p.max_range > 0 else None
        n = max(1, int(math.ceil(p.initial_size_m * self.inv_res)))
        self.grid = np.full((n, n), tk.UNKNOWN, dtype=np.uint16)
        self.touched = np.zeros((n, n), dtype=np.bool_)
        self.origin_x = self.origin_y = -0.5 * n * self.resolution
        self.margin = max(1, int(math.ceil(p.grow_margin_m * self.inv_res)))
        self.rng = np.random.default_rng(p.seed)
        self.pose: np.ndarray | None = None  # base in map
        self.last_odom: np.ndarray | None = None
        self.last_score = float("nan")
        self.last_tried = 0
        self.odom_error = OdometryErrorModel(
            p.odom_error_xy_per_m,
            p.odom_error_yaw_per_rad,
            p.odom_error_yaw_per_m,
        )
        self.swept = 0  # scans whose search started from a sweep (large motion)

    # --- SlamCore ---------------------------------------------------------------------------
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        beams = split_beams(scan, self.params.min_range, self.max_range)
        odom_a = as_array(odom) if odom is not None else None
        large_motion = False
        if self.pose is None:
            self.pose = odom_a.copy() if odom_a is not None else np.zeros(3)
            laser = compose(self.pose, self.laser_pose)
        else:
            pred = self.pose
            increment = None
            if odom_a is not None and self.last_odom is not None:
                increment = relative(self.last_odom, odom_a)
                pred = compose(self.pose, increment)
            laser = compose(pred, self.laser_pose)
            swept_before = self.swept
            if len(beams.hits):
                laser = self._search(laser, beams.hits, increment)
            large_motion = self.swept > swept_before
            self.pose = compose(laser, inverse(self.laser_pose))
        if odom_a is not None:
            self.last_odom = odom_a
        self._integrate(laser, beams, large_motion)
        return as_pose(self.pose)

    def occupancy_grid(self) -> OccupancyGrid:
        return OccupancyGrid(
            data=tk.to_percent(self.grid, self.touched),
            resolution=self.resolution,
            origin_x=self.origin_x,
            origin_y=self.origin_y,
        )

    # --- internals --------------------------------------------------------------------------
    def _search(
        self, laser: np.ndarray, hits: np.ndarray, increment: np.ndarray | None = None
    ) -> np.ndarray:
        """Hill climbing from the prior `laser`; when the odometry `increment` since the last
        scan is large, from the best pose of a sweep of its error window instead. With
        trust_region, within that window (or 3 initial sigmas) around the start."""
        max_dxy = max_dth = math.inf
        if increment is not None and self.params.trust_region:
            w_xy, w_yaw = self.odom_error.window(increment)
            # never narrower than 3 initial sigmas: the matcher must still correct what the
            # odometry missed entirely (test_tiny_slam: 0.22 m with a zero increment)
            max_dxy = max(w_xy, 3.0 * self.params.sigma_xy)
            max_dth = max(w_yaw, 3.0 * self.params.sigma_theta)
        if increment is not None and self.params.motion_sweep:
            laser = self._sweep(laser, hits, increment)
        noise = self.rng.standard_normal((self.params.max_iterations, 3))
        x, y, th, score, self.last_tried = tk.monte_carlo_search(
            self.grid,
            self.inv_res,
            self.origin_x,
            self.origin_y,
            np.ascontiguousarray(hits),
            float(laser[0]),
            float(laser[1]),
            float(laser[2]),
            self.params.sigma_xy,
            self.params.sigma_theta,
            noise,
            self.params.failures_to_halve,
            self.params.bilinear,
            self.params.min_sigma_xy,
            max_dxy,
            max_dth,
        )
        self.last_score = score
        return np.array([x, y, math.atan2(math.sin(th), math.cos(th))])

    def _sweep(self, laser: np.ndarray, hits: np.ndarray, increment: np.ndarray) -> np.ndarray:
        w_xy, w_yaw = self.odom_error.window(increment)
        p = self.params
        if w_xy < p.sweep_min_xy and w_yaw < p.sweep_min_yaw:
            return laser  # the prior is within the hill climbing's reach
        dxy = sweep_offsets(w_xy, self.params.sweep_step_xy)
        dth = sweep_offsets(w_yaw, self.params.sweep_step_yaw)
        if len(dxy) == 1 and len(dth) == 1:
            return laser  # the prior is within the hill climbing's reach
        self.swept += 1
        x, y, th, _ = tk.sweep_search(
            self.grid,
            self.inv_res,
            self.origin_x,
            self.origin_y,
            np.ascontiguousarray(hits),
            float(laser[0]),
            float(laser[1]),
            float(laser[2]),
            dxy,
            dth,
            self.params.bilinear,
        )
        return np.array([x, y, th])

    def _integrate(self, laser: np.ndarray, beams: Beams, large_motion: bool = False) -> None:
        rays = beams.rays(self.max_range)
        ends_a, ranges_a, is_hit_a = rays.ends, rays.lengths, rays.is_hit
        if len(ends_a) == 0:
            return
        # the ray of a hit runs half a hole beyond it: that end must fit in the grid too
        ext = ends_a * ((ranges_a + 0.5 * self.params.hole_width) / ranges_a)[:, None]
        world = transform_points(laser, ext)
        self._ensure_contains(np.vstack([world, laser[None, :2]]))
        tk.update_map(
            self.grid,
            self.touched,
            self.inv_res,
            self.origin_x,
            self.origin_y,
            float(laser[0]),
            float(laser[1]),
            float(laser[2]),
            np.ascontiguousarray(ends_a),
            np.ascontiguousarray(ranges_a),
            is_hit_a,
            self.params.hole_width,
            self.params.quality_large_motion if large_motion else self.params.quality,
        )

    def _ensure_contains(self, xy: np.ndarray) -> None:
        cells = np.column_stack(
            [(xy[:, 0] - self.origin_x) * self.inv_res, (xy[:, 1] - self.origin_y) * self.inv_res]
        )
        pad = growth_padding(cells, self.grid.shape, self.margin)
        if pad is None:
            return
        self.grid = np.pad(self.grid, pad, constant_values=tk.UNKNOWN)
        self.touched = np.pad(self.touched, pad, constant_values=False)
        self.origin_x -= pad[1][0] * self.resolution
        self.origin_y -= pad[0][0] * self.resolution
