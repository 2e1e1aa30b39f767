# Defaults of the built-in `odom_slam` node: the dead-reckoning baseline (the pose is the
# odometry's, the map is log-odds mapping along it). Floats must stay floats.
/**:
  ros__parameters:
    resolution: 0.05            # m per cell: benchmark-wide
    max_range: 0.0              # m, cap for no-return clearing; 0 = no-return beams clear nothing
    laser_pose: [0.0, 0.0, 0.0] # base -> laser [x, y, yaw]; the harness passes the sequence's
