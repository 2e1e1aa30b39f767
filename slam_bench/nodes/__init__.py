"""ROS 2 nodes: player, recorder, evaluator, monitor and the SLAM wrappers. Only here rclpy."""
