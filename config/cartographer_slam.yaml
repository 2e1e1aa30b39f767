# Cartographer 2D (Hess, Kohler, Rapp, Andor 2016) defaults for the built-in
# `cartographer_slam` node. Sources: cartographer's configuration_files/trajectory_builder_2d.lua
# (range data, matchers, motion filter, submaps) and pose_graph.lua (constraint builder,
# optimisation). "here:" marks a departure and its measured reason (see
# slam_bench/slam/cartographer/params.py). Floats must stay floats.
/**:
  ros__parameters:
    # range data (trajectory_builder_2d)
    min_range: 0.0                       # m
    max_range: 30.0                      # m
    missing_data_ray_length: 5.0         # m, no-return beams clear this far
    voxel_filter_size: 0.025             # m
    adaptive_voxel_max_length: 0.5       # m, points for local matching
    adaptive_voxel_min_num_points: 200
    adaptive_voxel_max_range: 50.0       # m
    loop_closure_voxel_max_length: 0.9   # m, points kept with each node for loop closure
    loop_closure_voxel_min_num_points: 100
    # local matching
    use_online_correlative_scan_matching: true   # here: on (cartographer: off; no IMU here)
    rt_linear_search_window: 0.1         # m
    rt_angular_search_window: 0.3490658503988659  # rad (20 deg)
    rt_translation_delta_cost_weight: 0.1
    rt_rotation_delta_cost_weight: 0.1
    ceres_occupied_space_weight: 1.0
    ceres_translation_weight: 10.0
    ceres_rotation_weight: 40.0
    ceres_max_iterations: 20
    # motion filter
    motion_filter_max_time_s: 5.0
    motion_filter_max_distance_m: 0.2
    motion_filter_max_angle_rad: 0.017453292519943295  # 1 deg
    # submaps
    num_range_data: 90
    resolution: 0.05                     # m
    hit_probability: 0.55
    miss_probability: 0.49
    # pose graph (pose_graph.lua)
    optimize_every_n_nodes: 90
    sampling_ratio: 0.3
    max_constraint_distance: 15.0        # m
    min_score: 0.55
    loop_closure_translation_weight: 11000.0
    loop_closure_rotation_weight: 100000.0
    bb_linear_search_window: 2.0         # m; here: 2 (cartographer: 7): corridor aliases
    bb_angular_search_window: 0.5235987755982988  # rad (30 deg)
    branch_and_bound_depth: 7
    lc_ceres_occupied_space_weight: 20.0
    lc_ceres_translation_weight: 10.0
    lc_ceres_rotation_weight: 1.0
    lc_ceres_max_iterations: 10
    matcher_translation_weight: 500.0
    matcher_rotation_weight: 1600.0
    huber_scale: 10.0
    local_slam_pose_translation_weight: 100000.0
    local_slam_pose_rotation_weight: 100000.0
    odometry_translation_weight: 100000.0
    odometry_rotation_weight: 100000.0
    optimizer_max_iterations: 50
    max_num_final_iterations: 200
    # slam_bench
    # odometry as the pose extrapolator (cartographer_ros use_odometry). false (constant velocity
    # from the matched poses): on config/long-tour.yaml (odometry 5 % long) final ATE 0.010 m
    # against 0.049 m (local SLAM takes part of odometry's scale error), but intel-raw-part
    # loses track (50.6 m): see slam_bench/slam/cartographer/slam.py
    use_odometry: true
    odometry_constraints: false          # odometry residuals between consecutive nodes
    background_optimization: true        # false: loop closure and optimisation on the scan thread
    max_search_lag_nodes: 30             # a new node's searches waiting longer go behind newer work
    finish_search_budget_s: 4.0          # at the end: wall s for queued searches (cartographer: all)
    publish_map_to_odom: true            # map -> odom on /tf (where tf2_msgs exists)
    laser_pose: [0.0, 0.0, 0.0]          # base -> laser [x, y, yaw]; the harness passes the sequence's
