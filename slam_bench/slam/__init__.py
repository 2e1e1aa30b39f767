"""ROS-free SLAM algorithm cores (numpy/numba). Node wrappers live in slam_bench.nodes."""
