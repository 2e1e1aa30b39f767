# The benchmark a pull request runs (slam-bench-gate.yml): short enough for every change, long
# enough to move when the SLAM gets worse. A SLAM project lists its own sequences and its own
# algorithm here (`command:` and `parameters:`, README "Configuration reference"); the
# odometry baseline shows what "no SLAM" gives on the same sequence.
iterations: 2              # two runs of a stochastic SLAM, so the comparison sees a spread
jobs: 2
rate: 0                    # as fast as the SLAM keeps up
limits:
  startup_timeout_s: 60
  stall_timeout_sim_s: 20
  wall_timeout_s: 240
  final_map_grace_s: 10
sequences:
  - name: synth
    synthetic:
      length: 5            # metres of path: a few seconds of sequence
      seed: 2
algorithms:
  - name: odom_slam
    builtin: odom_slam
    iterations: 1          # deterministic: every run alike
  - name: tiny_slam
    builtin: tiny_slam
