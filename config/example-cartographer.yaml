# Google Cartographer (cartographer_ros) in a full ROS 2 Jazzy install:
#   sudo apt install ros-jazzy-cartographer-ros && source /opt/ros/jazzy/setup.bash
# Cartographer reads its tuning from a Lua file (not ROS parameters) and publishes the grid
# from a second node; a small wrapper script starts both. Write cartographer_2d.sh next to
# this file (chmod +x):
#   #!/bin/sh
#   # cartographer_2d.sh: both nodes in one process group; slam_bench stops the group.
#   ros2 run cartographer_ros cartographer_node -configuration_directory "$(dirname "$0")" \
#     -configuration_basename slam_bench_2d.lua "$@" &
#   exec ros2 run cartographer_ros cartographer_occupancy_grid_node -resolution 0.05 "$@"
# slam_bench_2d.lua: the stock backpack_2d.lua with tracking_frame = "base_link",
# published_frame = "odom", provide_odom_frame = false, use_odometry = true,
# num_laser_scans = 1, num_multi_echo_laser_scans = 0, and
# publish_tracked_pose = true (the pose on /tracked_pose as PoseStamped).
iterations: 3
jobs: 2
rate: 1

sequences:
  - name: synthetic-stata
    synthetic: {length: 100}

algorithms:
  - name: cartographer
    command: [./cartographer_2d.sh]
    parameters:
      use_sim_time: true
    remappings:
      scan: /scan
      odom: /odom
    pose:
      topic: /tracked_pose
      type: PoseStamped
    map_topic: /map
