"""slam_bench: benchmark 2D laser SLAM the way Filatov et al. (2017) describe.

Package layout (what each folder may import):
- core/          plain data types and geometry; numpy only.
- datasets/      readers, converter, synthetic generator; core + rosbags, never rclpy.
- metrics/       trajectory and map metrics on plain arrays; core + numpy/scipy/OpenCV.
- slam/          ROS-free SLAM algorithm cores; core + numpy/numba.
- nodes/         ROS 2 nodes (rclpy) wrapping the above; the only place that imports rclpy.
- orchestration/ config, run supervision, executors; starts node processes, never imports rclpy.
- results/       the results folder layout and atomic file writing; shared by orchestration/report.
- report/        the HTML report, from a results folder alone.
- cli/           the `slam-bench` console script and its subcommands.
"""

__version__ = "0.1.0"
