"""vinySLAM (Huletski, Kartashov, Krinkin, "VinySLAM: an indoor SLAM method for low-cost
platforms based on the transferable belief model", IROS 2017) as a SlamCore.

The paper's text could not be read here (the stored corpora do not hold it): the method is
taken from the authors' own implementation, the OSLL slam-constructor (its README cites the
paper for vinySLAM), read, not copied. Followed, with its defaults
(config/slams/viny_slam_base.properties, config/common/monte_carlo_scan_matching.properties):
- the map cell is a TBM belief over {occupied, empty}: masses occupied / empty / unknown; an
  observation of probability p and quality q is the belief (p q, (1 - p) q, 1 - q), and it
  is combined with the cell by the conjunctive rule with the conflict renormalised away
  (Dempster's rule; slam_bench/slam/viny_kernels.py). Occupied: p 0.95, quality 0.04; empty:
  p 0.01, quality 0.003; times the scan quality: 0.9 when the matcher moved the pose, 0.6
  when it kept the prediction (the raw odometry pose);
- wall blurring 0.3 m: cells up to 0.3 m before a hit get an observation whose occupancy
  rises quadratically towards the hit, with the empty quality;
- the scan-to-map cost: each hit is a sure-obstacle observation, its score
  1 - discrepancy(cell, observation), the discrepancy counting unknown mass half and the known
  part as the mean of the combination's conflict and the occupied-mass difference (the
  bounded form the authors' code uses in place of its earlier conflict + |d occupied| +
  unknown, "to put the discrepancy in [0; 1]");
  the scan's score is the mean over hits weighted by vinySLAM's point weights (3 within
  ~26 deg of the scanner's axis, 2 within ~37 deg, else |sin| + |cos| of the beam angle,
  times sqrt(range));
- tinySLAM's Monte-Carlo scan matcher as slam-constructor has it (its own kernel here, not
  tiny_slam's, whose search halves the sigmas after a run of failures and goes on): Gaussian
  samples around the best pose, at most 100 samples, stop after 20 failures, halve the sigmas
  on a late improvement (after more than 20 // 3 failures); the sigmas: see below;
- every ray updates every cell it crosses, once per ray (a cell crossed by many rays of a
  scan gets many weak observations);
- the published map: the probability of occupied among the known mass, o / (o + e) (the
  original's "tbm_consistent" cells); never-observed cells are unknown (-1).

Departures, each a parameter (the figures: docs/slam/viny.md):
- matcher sigmas 0.02 m / 0.01 rad, a tenth of the original's 0.2 / 0.1: at 40 Hz the
  prediction is mm off, a sample 0.2 m away is almost never better and the sigmas shrink only
  after an improvement, so with the original's the matcher is nearly idle and the map follows
  the odometry. The price: one scan's search reaches only a few cm, so a jump between scans
  larger than that is followed over several scans, or not at all;
- `bilinear`: the score of a hit is interpolated between the four nearest cell centres (as
  tiny_slam does) instead of read from the one cell (the original); better on a real 5 Hz log,
  a little worse and slower on the synthetic sequence; on a map seen from a single pose the
  interpolated score is biased by a few cm (cause not pinned down; a run's many views hide it);
- `no_return_clears` off: beams with no return clear nothing, as in the other built-ins (the
  original clears them to range_max: ros/skip_exceeding_lsr_vals false). Dropouts in the middle
  of a building, cleared to the maximum range, cross walls and erode them;
- resolution 5 cm, the benchmark's common resolution (slam-constructor's viny default is
  10 cm);
- the odometry increment is composed in SE(2) (the original adds x/y/theta differences,
  which is the same only while the map and odometry frames are aligned; not measured);
- the seed is a parameter (the original seeds from std::random_device), so a run is
  repeatable and the harness's iterations differ by their seeds.

No loop closure and a single hypothesis: a seed whose search misses one hard scan keeps the
error it made, as tiny_slam's runs do.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slam_bench.core.geometry import as_array, as_pose, compose, inverse, relative, transform_points
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam import viny_kernels as vk
from slam_bench.slam.base import SlamCore
from slam_bench.slam.core_params import CoreParams, build_params, defaults_of
from slam_bench.slam.grid_growth import growth_padding
from slam_bench.slam.scan_points import split_beams


class VinyParams(CoreParams):
    """viny_slam's parameters, slam-constructor's defaults (config/viny_slam.yaml)."""

    resolution: float = 0.05  # m per cell (benchmark-wide; slam-constructor viny: 0.1)
    occupied_prob: float = 0.95  # slam/occupancy_estimator/base_occupied/prob
    occupied_quality: float = 0.04  # slam/occupancy_estimator/base_occupied/qual
    empty_prob: float = 0.01  # slam/occupancy_estimator/base_empty/prob
    empty_quality: float = 0.003  # slam/occupancy_estimator/base_empty/qual
    corrected_pose_quality: float = 0.9  # slam/mapping/corrected_pose_quality
    raw_pose_quality: float = 0.6  # slam/mapping/raw_pose_quality
    blur: float = 0.3  # m, slam/mapping/blur
    # m and rad; slam/scmtch/MC/dispersion/translation 0.2 and rotation 0.1 in the original,
    # a tenth here: see the module docstring for what the original's values measure
    sigma_xy: float = 0.02
    sigma_theta: float = 0.01
    failed_attempts_limit: int = 20  # slam/scmtch/MC/dispersion/failed_attempts_limit
    attempts_limit: int = 100  # slam/scmtch/MC/attempts_limit
    bilinear: bool = True  # interpolate the score between cell centres (ours; see docstring)
    no_return_clears: bool = False  # clear no-return beams to range_max (ours: off; see docstring)
    min_range: float = 0.0  # m, beams shorter than this are ignored
    # m, cap for trusting returns and clearing (slam/mapping/max_range); 0 = off
    max_range: float = 0.0
    initial_size_m: float = 20.0
    grow_margin_m: float = 5.0
    seed: int = 0  # slam/scmtch/MC/seed (the original: random)


DEFAULTS: dict[str, Any] = defaults_of(VinyParams)


def point_weights(hits: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """vinySLAM's scan point weights: points near the scanner's axis (|cos| > 0.9: 3,
    > 0.8: 2) count more than the |sin| + |cos| of the others, and every weight grows with
    the square root of the range (a far point constrains the heading more)."""
    a = np.arctan2(hits[:, 1], hits[:, 0])
    ac, as_ = np.abs(np.cos(a)), np.abs(np.sin(a))
    w = np.where(ac > 0.9, 3.0, np.where(ac > 0.8, 2.0, ac + as_))
    return np.ascontiguousarray(w * np.sqrt(ranges), dtype=np.float64)


class VinySlam(SlamCore):
    """SlamCore: process(scan, odom) -> base pose in the map frame."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(VinyParams, "viny_slam", params, kwargs)
        self.params = p
        self.resolution = p.resolution
        self.inv_res = 1.0 / self.resolution
        self.laser_pose = as_array(p.laser_pose)
        self.max_range = p.max_range if p.max_range > 0 else None
        n = max(1, int(math.ceil(p.initial_size_m * self.inv_res)))
        self.grid = np.zeros((n, n, 2), dtype=np.float32)  # (o, e); u = 1 - o - e
        self.origin_x = self.origin_y = -0.5 * n * self.resolution
        self.margin = max(1, int(math.ceil(p.grow_margin_m * self.inv_res)))
        self.rng = np.random.default_rng(p.seed)
        self.pose: np.ndarray | None = None  # base in map
        self.last_odom: np.ndarray | None = None
        self.last_score = float("nan")
        self.last_tried = 0
        self.last_quality = float("nan")

    # --- SlamCore ---------------------------------------------------------------------------
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        beams = split_beams(scan, self.params.min_range, self.max_range)
        odom_a = as_array(odom) if odom is not None else None
        pred = (
            self.pose
            if self.pose is not None
            else (odom_a.copy() if odom_a is not None else np.zeros(3))
        )
        if self.pose is not None and odom_a is not None and self.last_odom is not None:
            pred = compose(self.pose, relative(self.last_odom, odom_a))
        laser = compose(pred, self.laser_pose)
        improved = False
        if len(beams.hits):
            laser, improved = self._search(laser, beams.hits, beams.hit_ranges)
        self.pose = compose(laser, inverse(self.laser_pose))
        if odom_a is not None:
            self.last_odom = odom_a
        self.last_quality = float(
            self.params.corrected_pose_quality if improved else self.params.raw_pose_quality
        )
        self._integrate(laser, scan, beams.hits, beams.no_return_dirs)
        return as_pose(self.pose)

    def occupancy_grid(self) -> OccupancyGrid:
        return OccupancyGrid(
            data=vk.to_percent(self.grid),
            resolution=self.resolution,
            origin_x=self.origin_x,
            origin_y=self.origin_y,
        )

    # --- internals --------------------------------------------------------------------------
    def _search(
        self, laser: np.ndarray, hits: np.ndarray, ranges: np.ndarray
    ) -> tuple[np.ndarray, bool]:
        noise = self.rng.standard_normal((self.params.attempts_limit, 3))
        x, y, th, score, self.last_tried, improved = vk.monte_carlo_search(
            self.grid,
            self.inv_res,
            self.origin_x,
            self.origin_y,
            np.ascontiguousarray(hits),
            point_weights(hits, ranges),
            float(laser[0]),
            float(laser[1]),
            float(laser[2]),
            self.params.sigma_xy,
            self.params.sigma_theta,
            noise,
            self.params.failed_attempts_limit,
            self.params.bilinear,
        )
        self.last_score = score
        return np.array([x, y, math.atan2(math.sin(th), math.cos(th))]), improved

    def _integrate(
        self, laser: np.ndarray, scan: LaserScan, hits: np.ndarray, no_return_dirs: np.ndarray
    ) -> None:
        ends = [hits]
        if self.params.no_return_clears and len(no_return_dirs):
            cap = min(float(scan.range_max), self.max_range or math.inf)
            ends.append(no_return_dirs * cap)
        ends_a = np.ascontiguousarray(np.concatenate(ends, axis=0))
        if len(ends_a) == 0:
            return
        is_hit = np.zeros(len(ends_a), dtype=np.bool_)
        is_hit[: len(hits)] = True
        world = transform_points(laser, ends_a)
        self._ensure_contains(np.vstack([world, laser[None, :2]]))
        p = self.params
        vk.update_map(
            self.grid,
            self.inv_res,
            self.origin_x,
            self.origin_y,
            float(laser[0]),
            float(laser[1]),
            float(laser[2]),
            ends_a,
            is_hit,
            p.occupied_prob,
            p.occupied_quality,
            p.empty_prob,
            p.empty_quality,
            self.last_quality,
            p.blur,
        )

    def _ensure_contains(self, xy: np.ndarray) -> None:
        cells = np.column_stack(
            [(xy[:, 0] - self.origin_x) * self.inv_res, (xy[:, 1] - self.origin_y) * self.inv_res]
        )
        pad = growth_padding(cells, (self.grid.shape[0], self.grid.shape[1]), self.margin)
        if pad is None:
            return
        self.grid = np.pad(self.grid, (pad[0], pad[1], (0, 0)), constant_values=0.0)
        self.origin_x -= pad[1][0] * self.resolution
        self.origin_y -= pad[0][0] * self.resolution
