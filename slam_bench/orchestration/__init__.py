"""Benchmark matrix: config, isolated supervised runs, executors. Starts nodes; no rclpy."""
