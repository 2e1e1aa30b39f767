"""slam_bench: benchmark 2D laser SLAM the way Filatov et al. (2017) describe.

Package layout, bottom to top. Each folder may import only the ones listed after it (and the
standard library and third-party packages); test/project/test_layers.py enforces it on every import,
function-level ones included:
- errors.py      the one exception family (caught in one place, cli/main.py).
- protocol.py    the inter-process protocol: exit codes, states, topics, file names, metric
                 names; imports nothing of slam_bench.
- core/          plain data types and geometry, and the checks every reader makes of a file
                 before it opens it (input_files, safe_yaml): errors, protocol.
- results/       the results folder's file names and atomic file writing, which every writer of
                 files uses: core, errors, protocol.
- datasets/      readers, writers, converter, synthetic generator: core, results, errors, protocol.
- slam/          ROS-free SLAM algorithm cores: core, errors, protocol.
- metrics/       trajectory and map metrics on arrays, and evaluate.py, which reads the files
                 through datasets/ and writes the metric files: core, datasets, results, errors,
                 protocol.
- report/        the HTML report, from a results folder alone: core, datasets, metrics, results,
                 errors, protocol.
- compare/       two results folders compared, and the regression gate on thresholds (ROS-free,
                 apart from report/, which shows one folder alone): core, report, results,
                 errors, protocol.
- nodes/         ROS 2 nodes wrapping the above; the only folder that imports rclpy or ROS
                 message packages: core, datasets, metrics, slam, results, errors, protocol
                 (and monitor.py the orchestrator's registry of running benchmarks).
- orchestration/ config, run supervision, executors; starts node processes, never imports
                 nodes/ or rclpy: core, datasets, metrics, report, results, errors, protocol
                 (and builtins.py the registry of built-in SLAMs, which imports no SLAM core).
- service/       `slam-bench serve`, the web service; it runs each job as an orchestrate child
                 process and reads live metrics from a monitor child, so it imports no ROS:
                 core, datasets, report, results, orchestration, errors, protocol.
- cli/           the `slam-bench` console script: everything above; nodes/ only for `monitor`.
"""

__version__ = "0.1.0"
