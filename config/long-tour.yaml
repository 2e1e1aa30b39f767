# A long synthetic tour (400 m, about 10 minutes) of the office floor with worse odometry and
# a 10 Hz laser: drift that a graph SLAM's loop closures must take out, where hector_slam's
# ATE exceeds 0.3 m. Deterministic (seed 1); every option not named here is the default
# sequence's (docs/inputs.md §5). The figures of the built-ins on it (measured with
# benchmarks/bench_slam.py, which gives a harness run's poses without ROS) are in
# the README ("config/long-tour.yaml").
#   slam-bench orchestrate config/long-tour.yaml --output results-long-tour
# The same sequence without ROS (per-scan and final trajectories, maps and their metrics):
#   .venv/bin/python benchmarks/bench_slam.py --sequence synthetic --synth length=400 \
#     --synth rate=10 --synth odom_yaw_bias_deg_per_min=6.0 --synth odom_rot_noise=0.05 \
#     --synth odom_scale_error=0.05 --algorithms odom,tiny,hector,cartographer --maps maps
iterations: 1
jobs: 1
rate: 0            # as fast as each SLAM keeps up (cartographer_slam's background work lags)

limits:
  wall_timeout_s: 3600

sequences:
  - name: synthetic-long-tour
    synthetic:
      seed: 1
      length: 400                   # m of path, about 580 s
      rate: 10                      # laser scans per second (default 40)
      odom_yaw_bias_deg_per_min: 6.0   # heading drift while moving (default 1)
      odom_rot_noise: 0.05          # rad per sqrt(rad) turned (default 0.01)
      odom_scale_error: 0.05        # relative distance error (default 0.02)

algorithms:
  - odom_slam
  - tiny_slam
  - hector_slam
  - cartographer_slam
