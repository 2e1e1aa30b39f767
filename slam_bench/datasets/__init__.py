"""Sequence readers (by file content), converter and the synthetic generator; no rclpy."""
