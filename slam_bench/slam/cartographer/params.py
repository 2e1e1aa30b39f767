"""Defaults of the built-in cartographer_slam, with where each comes from.

Sources: cartographer's configuration_files/trajectory_builder_2d.lua (local SLAM) and
pose_graph.lua (global SLAM) at the reference commit; the keys are flat because ROS 2
parameters files are. Departures from those files are marked "here:" with the reason.
"""

from __future__ import annotations

import math
from typing import Any

from slam_bench.slam.core_params import CoreParams, defaults_of


class CartographerParams(CoreParams):
    """cartographer_slam's parameters, Cartographer's 2D defaults
    (config/cartographer_slam.yaml)."""

    # --- range data (trajectory_builder_2d) ---
    min_range: float = 0.0  # m
    max_range: float = 30.0  # m
    missing_data_ray_length: float = 5.0  # m, no-return beams clear this far
    voxel_filter_size: float = 0.025  # m, before insertion
    adaptive_voxel_max_length: float = 0.5  # m, points for local matching
    adaptive_voxel_min_num_points: int = 200
    adaptive_voxel_max_range: float = 50.0  # m
    loop_closure_voxel_max_length: float = 0.9  # m, points kept with each node for loop closure
    loop_closure_voxel_min_num_points: int = 100
    # --- local matching ---
    # here: on (cartographer: off); the sequences have no IMU, and the paper (Sec. V-A) uses
    # the correlative search as the initial guess when no other sensor gives one
    use_online_correlative_scan_matching: bool = True
    rt_linear_search_window: float = 0.1  # m
    rt_angular_search_window: float = math.radians(20.0)  # rad
    rt_translation_delta_cost_weight: float = 0.1
    rt_rotation_delta_cost_weight: float = 0.1
    ceres_occupied_space_weight: float = 1.0
    ceres_translation_weight: float = 10.0
    ceres_rotation_weight: float = 40.0
    ceres_max_iterations: int = 20
    # --- motion filter ---
    motion_filter_max_time_s: float = 5.0
    motion_filter_max_distance_m: float = 0.2
    motion_filter_max_angle_rad: float = math.radians(1.0)
    # --- submaps ---
    num_range_data: int = 90
    resolution: float = 0.05  # m
    hit_probability: float = 0.55
    miss_probability: float = 0.49
    # --- pose graph (pose_graph.lua) ---
    optimize_every_n_nodes: int = 90
    sampling_ratio: float = 0.3
    max_constraint_distance: float = 15.0  # m
    min_score: float = 0.55
    loop_closure_translation_weight: float = 1.1e4
    loop_closure_rotation_weight: float = 1e5
    # here: 2 m (cartographer: 7 m): on the default synthetic sequence the 7 m window accepted
    # corridor aliases metres off (docs/slam/cartographer.md)
    bb_linear_search_window: float = 2.0  # m
    bb_angular_search_window: float = math.radians(30.0)  # rad
    branch_and_bound_depth: int = 7
    lc_ceres_occupied_space_weight: float = 20.0
    lc_ceres_translation_weight: float = 10.0
    lc_ceres_rotation_weight: float = 1.0
    lc_ceres_max_iterations: int = 10
    matcher_translation_weight: float = 5e2
    matcher_rotation_weight: float = 1.6e3
    huber_scale: float = 10.0
    local_slam_pose_translation_weight: float = 1e5
    local_slam_pose_rotation_weight: float = 1e5
    odometry_translation_weight: float = 1e5
    odometry_rotation_weight: float = 1e5
    optimizer_max_iterations: int = 50
    max_num_final_iterations: int = 200
    # --- slam_bench ---
    # odometry as the pose extrapolator's motion between scans (cartographer_ros use_odometry);
    # false: constant velocity, better where odometry has a scale error and scans come fast,
    # lost on a 5 Hz log with abrupt turns (docs/slam/cartographer.md, "Long tour")
    use_odometry: bool = True
    # odometry as residuals between consecutive nodes (cartographer: when use_odometry)
    odometry_constraints: bool = False
    # false: loop closure and optimisation run inline on the scan thread (tests, profiling)
    background_optimization: bool = True
    # a new node's loop-closure searches that have waited for more than this many newer
    # nodes go behind the newer work (pose_graph.py: what lags is the past, not the present)
    max_search_lag_nodes: int = 30
    # at the end of the sequence, wait at most this long (wall s) for the queued searches
    # before the final optimisation (cartographer waits for all): the harness waits
    # final_map_grace_s (10 s) for the final map
    finish_search_budget_s: float = 4.0


DEFAULTS: dict[str, Any] = defaults_of(CartographerParams)
