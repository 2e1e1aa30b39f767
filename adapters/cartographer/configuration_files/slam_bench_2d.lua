-- slam_bench's configuration of Cartographer 2D for adapters/cartographer, in the shape of
-- cartographer_ros's configuration files (cartographer_node reads these keys): the library's
-- own defaults (map_builder.lua, trajectory_builder.lua and what they include, from the
-- pinned source) with the two settings every 2D cartographer_ros configuration without an IMU
-- makes. The node-level keys are cartographer_ros's; the ones the contract has no use for
-- (frames, publishing periods, other sensors' ratios) are read and ignored by the adapter.
-- A parameter of the adapter overrides any key (adapters/cartographer/README.md).
include "map_builder.lua"
include "trajectory_builder.lua"

options = {
  map_builder = MAP_BUILDER,
  trajectory_builder = TRAJECTORY_BUILDER,
  map_frame = "map",
  tracking_frame = "base_link",
  published_frame = "base_link",
  odom_frame = "odom",
  provide_odom_frame = false,
  publish_frame_projected_to_2d = false,
  use_pose_extrapolator = true,
  use_odometry = true,            -- slam_bench's sequences have odometry
  use_nav_sat = false,
  use_landmarks = false,
  num_laser_scans = 1,            -- one sensor_msgs/LaserScan topic
  num_multi_echo_laser_scans = 0,
  num_subdivisions_per_laser_scan = 1,
  num_point_clouds = 0,
  lookup_transform_timeout_sec = 0.2,
  submap_publish_period_sec = 0.3,
  pose_publish_period_sec = 5e-3,
  trajectory_publish_period_sec = 30e-3,
  rangefinder_sampling_ratio = 1.,
  odometry_sampling_ratio = 1.,
  fixed_frame_pose_sampling_ratio = 1.,
  imu_sampling_ratio = 1.,
  landmarks_sampling_ratio = 1.,
}

MAP_BUILDER.use_trajectory_builder_2d = true
TRAJECTORY_BUILDER_2D.use_imu_data = false  -- slam_bench has no IMU (the library's default: true)

return options
