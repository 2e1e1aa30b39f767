"""Cartographer's 2D SLAM (Hess, Kohler, Rapp, Andor 2016, "Real-Time Loop Closure in 2D
LIDAR SLAM") as a SlamCore, with cartographer's own 2D defaults (see params.py).

Follows the paper and cartographer's trajectory builder and pose graph:
- local SLAM: every scan is matched against the older of the two active submaps, a
  real-time correlative search for the initial guess (Sec. V-A; on by default here) and then
  the least-squares fit on the bicubically interpolated probability grid with translation and
  rotation weights (Sec. IV-C); the motion filter decides which scans are inserted
  (submaps.py: hit/miss odds 0.55/0.49, 90 range data, two active submaps);
- global SLAM (pose_graph.py): each inserted scan is a node with intra-submap constraints;
  loop closures by branch-and-bound over precomputed max-grids (Algorithm 3, depth 7,
  window 7 m / 30 deg, sampling ratio 0.3, min score 0.55, within 15 m); sparse pose
  adjustment with a Huber loss on loop closures every 90 nodes, on a background thread;
- the pose of every scan is its local pose carried into the optimised frame by the
  local-to-global transform (map_to_odom() gives map -> odom for the TF), and the map is the
  submaps assembled at their optimised poses.

Departures, each with its reason (the figures: docs/slam/cartographer.md):
- the loop-closure linear search window is 2 m, not cartographer's 7 m: on the default
  synthetic sequence the 7 m window accepted corridor aliases (loop closures metres off that
  scored above the true pose) and the scan-by-scan ATE rose thirtyfold (params.py);
- the real-time correlative search is on (cartographer: off), the sequences having no IMU;
- the pose extrapolator is odometry when the sequence has it (cartographer_ros use_odometry),
  else constant velocity; odometry residuals in the graph are optional and off by default;
- Levenberg-Marquardt in numba (local and loop-closure refinement) and in scipy.sparse (the
  pose graph) in place of Ceres, with Ceres' residuals, weights and Huber loss; the graph
  solver reweights the Huber blocks (IRLS), which has the same minimum;
- the map is the submaps' log-odds summed at their optimised poses (cartographer_ros blends
  submap textures); the local frame starts at the first odometry pose, so map and odom
  coincide at the start; one trajectory, so no global (whole-map) localisation search;
- one worker thread, not cartographer's pool of 4, and it takes new nodes' searches and the
  optimisations before the searches of older nodes against new submaps (pose_graph.py):
  when it cannot keep up (an unpaced run on 2 shared cores), the correction of the current
  pose keeps up and the refinement of the past lags; at the end it waits at most
  finish_search_budget_s for the queued searches (cartographer waits for all), since the
  harness waits only final_map_grace_s for the final map.

What the published poses are: each scan's pose as known when it was processed, so a loop
closure corrects the scans after it, never those before. The final trajectory
(final_trajectory(), published once at the end: docs/slam-contract.md §4.3) is every scan
re-expressed in the final graph. The per-scan error left is the drift before a loop closure is
found and the wait for the next optimisation (every 90 nodes), which the published past never
sheds; a new local-to-global transform is taken up as cartographer's
ComputeLocalToGlobalTransform does, so that part is Cartographer's as published.

use_odometry stays true although, with a scale error in the odometry, local SLAM inherits a
fraction of it (the matcher pulls each translation to the odometry's prediction): without it
a 5 Hz log with abrupt turns loses track. A user whose odometry has a scale error and whose
scans come fast can set it false (docs/slam/cartographer.md, "Long tour").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from slam_bench.core.geometry import as_array, as_pose, compose, inverse, relative
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.base import SlamCore
from slam_bench.slam.cartographer.map_assembly import assemble
from slam_bench.slam.cartographer.motion_filter import MotionFilter
from slam_bench.slam.cartographer.params import CartographerParams
from slam_bench.slam.cartographer.pose_graph import PoseGraph
from slam_bench.slam.cartographer.range_data import (
    adaptive_voxel_filter,
    range_data_from_scan,
    to_frame,
)
from slam_bench.slam.cartographer.scan_matching import real_time_correlative, refine
from slam_bench.slam.cartographer.submaps import ActiveSubmaps
from slam_bench.slam.core_params import build_params


class CartographerSlam(SlamCore):
    """SlamCore: process(scan, odom) -> base pose in the map frame."""

    def __init__(self, params: dict[str, Any] | None = None, **kwargs: Any) -> None:
        p = build_params(CartographerParams, "cartographer_slam", params, kwargs)
        self.params = p
        self.laser_pose = as_array(p.laser_pose)
        self.submaps = ActiveSubmaps(
            p.num_range_data, p.resolution, p.hit_probability, p.miss_probability
        )
        self.motion_filter = MotionFilter(
            p.motion_filter_max_time_s,
            p.motion_filter_max_distance_m,
            p.motion_filter_max_angle_rad,
        )
        self.graph = PoseGraph(p)
        self.local_pose: np.ndarray | None = None
        self.odom_local: np.ndarray | None = None  # odom at local_pose's scan
        self.velocity = np.zeros(3)  # for the constant-velocity extrapolator, per second
        self.last_stamp: float | None = None
        self.scans = 0
        # per processed scan: the newest node at that time (-1: none yet) and the scan's local
        # pose, so final_trajectory() can carry every scan by its node's optimised pose
        self.anchor_node: list[int] = []
        self.anchor_local: list[np.ndarray] = []

    # --- SlamCore ---------------------------------------------------------------------------
    def process(self, scan: LaserScan, odom: Pose2D | None) -> Pose2D:
        p = self.params
        odom_a = as_array(odom) if odom is not None else None
        rd = range_data_from_scan(
            scan,
            p.min_range,
            p.max_range,
            p.missing_data_ray_length,
            p.voxel_filter_size,
        )
        pts = to_frame(
            self.laser_pose,
            adaptive_voxel_filter(
                rd.returns,
                p.adaptive_voxel_max_length,
                p.adaptive_voxel_min_num_points,
                p.adaptive_voxel_max_range,
            ),
        )
        pred = self._predict(scan.stamp, odom_a)
        pose = pred
        target = self.submaps.matching()
        if target is not None and len(pts) >= 3:
            initial = pred
            if p.use_online_correlative_scan_matching:
                initial, _ = real_time_correlative(
                    target,
                    pts,
                    pred,
                    p.rt_linear_search_window,
                    p.rt_angular_search_window,
                    p.rt_translation_delta_cost_weight,
                    p.rt_rotation_delta_cost_weight,
                )
            pose = refine(
                target,
                pts,
                pred[:2],
                initial,
                p.ceres_occupied_space_weight,
                p.ceres_translation_weight,
                p.ceres_rotation_weight,
                p.ceres_max_iterations,
            )
            pose[2] = float((pose[2] + np.pi) % (2 * np.pi) - np.pi)
        self._remember(scan.stamp, pose, odom_a)
        if not self.motion_filter.is_similar(scan.stamp, pose) and len(rd.returns):
            laser = compose(pose, self.laser_pose)
            inserted, finished, _ = self.submaps.insert(laser, rd.returns, rd.misses)
            lc_pts = to_frame(
                self.laser_pose,
                adaptive_voxel_filter(
                    rd.returns,
                    p.loop_closure_voxel_max_length,
                    p.loop_closure_voxel_min_num_points,
                    p.adaptive_voxel_max_range,
                ),
            )
            self.graph.add_node(scan.stamp, pose, lc_pts, odom_a, inserted, finished)
        self.scans += 1
        self.anchor_node.append(len(self.graph.nodes) - 1)
        self.anchor_local.append(pose.copy())
        return as_pose(self.graph.global_pose(pose))

    def occupancy_grid(self) -> OccupancyGrid:
        grid = assemble(self.graph.submap_poses(), self.params.resolution)
        return grid

    # --- beyond the SlamCore protocol ---------------------------------------------------------
    def finish(self) -> None:
        """End of the sequence: the queued searches (for at most finish_search_budget_s),
        then the final optimisation."""
        self.graph.finish(self.params.finish_search_budget_s)

    def close(self) -> None:
        self.graph.close()

    def final_trajectory(self) -> list[Pose2D]:
        """Every processed scan's pose in the optimised graph as it stands now (after finish():
        the final optimisation), in processing order: the scan's local pose carried by the
        newest node at or before it, node.global ⊕ (node.local⁻¹ ⊕ scan.local). This is the
        trajectory Hess et al. evaluate; process() returns the poses known scan by scan."""
        with self.graph.lock:
            nodes = [(n.global_pose.copy(), n.local_pose.copy()) for n in self.graph.nodes]
        out = []
        for k, local in zip(self.anchor_node, self.anchor_local):
            if k < 0:
                out.append(as_pose(self.graph.global_pose(local)))
                continue
            g, lp = nodes[k]
            out.append(as_pose(compose(g, relative(lp, local))))
        return out

    def map_to_odom(self) -> Pose2D | None:
        """map -> odom at the last scan: global base pose ⊕ odom⁻¹ (for a TF publisher)."""
        if self.local_pose is None or self.odom_local is None:
            return None
        g = self.graph.global_pose(self.local_pose)
        return as_pose(compose(g, inverse(self.odom_local)))

    # --- internals --------------------------------------------------------------------------
    def _predict(self, stamp: float, odom: np.ndarray | None) -> np.ndarray:
        if self.local_pose is None:
            return odom.copy() if odom is not None else np.zeros(3)
        if self.params.use_odometry and odom is not None and self.odom_local is not None:
            return compose(self.local_pose, relative(self.odom_local, odom))
        assert self.last_stamp is not None
        dt = max(0.0, stamp - self.last_stamp)
        return compose(self.local_pose, self.velocity * dt)

    def _remember(self, stamp: float, pose: np.ndarray, odom: np.ndarray | None) -> None:
        if self.local_pose is not None and self.last_stamp is not None:
            dt = stamp - self.last_stamp
            if dt > 1e-6:
                self.velocity = relative(self.local_pose, pose) / dt
        self.local_pose = pose.copy()
        self.odom_local = odom.copy() if odom is not None else None
        self.last_stamp = stamp
