# slam_toolbox (Steve Macenski) in a full ROS 2 Jazzy install:
#   sudo apt install ros-jazzy-slam-toolbox && source /opt/ros/jazzy/setup.bash
# The command is any argv; 'parameters' become a ROS parameters file passed with
# --ros-args --params-file, 'remappings' become -r FROM:=TO. use_sim_time is always set.
iterations: 3
jobs: 2
rate: 1                      # slam_toolbox's async node drops scans when fed faster

limits:
  startup_timeout_s: 60      # slam_toolbox waits for TF before it subscribes

sequences:
  - name: synthetic-stata
    synthetic: {length: 100}

algorithms:
  - name: slam_toolbox
    command: [ros2, run, slam_toolbox, async_slam_toolbox_node]
    parameters:
      odom_frame: odom
      map_frame: map
      base_frame: base_link
      scan_topic: /scan
      mode: mapping
      resolution: 0.05
      max_laser_range: 30.0
      map_update_interval: 2.0
      transform_publish_period: 0.02
    remappings: {}
    pose:
      topic: /pose               # slam_toolbox publishes PoseWithCovarianceStamped on /pose
      type: PoseWithCovarianceStamped
    map_topic: /map
    env:
      RCUTILS_COLORIZED_OUTPUT: "0"
