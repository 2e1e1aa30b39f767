# Third-party SLAMs through the contract: MRPT 2.5's ICP-SLAM, RBPF grid mapping and graph SLAM
# (Debian's libmrpt-*-dev, adapters/mrpt) as external `command:` SLAMs, beside the built-ins, on
# the synthetic Stata-like sequence and on the raw Intel log with the Kümmerle relations.
#   ./scripts/setup-env.sh        # installs MRPT from Debian and builds the adapter's bridge
#   slam-bench orchestrate config/third-party.yaml --output results-third-party
# MRPT's parameters are its shipped sample INIs (adapters/mrpt/README.md); `ini:` overrides
# single keys, and a key MRPT does not read is a start-up error (a failed run with its reason).
# ICP-SLAM is deterministic: 2 iterations show it (graph SLAM runs once, to save time). The
# RBPF is a particle filter: 2 iterations, each with its own seed (slam_bench passes
# `seed: <iteration>` to every SLAM); more iterations give a better spread, at ~3 min CPU each.
iterations: 1
jobs: 2
rate: 0            # lockstep: every MRPT SLAM answers each scan with one pose stamped with it
domain_base: 66

sequences:
  - name: intel-raw-part
    path: ../../shared/datasets/intel-raw-part/intel-raw-part.clf
    relations: ../../shared/datasets/intel/intel.relations
  - name: synthetic-stata
    synthetic: {length: 100, seed: 1}

algorithms:
  - name: mrpt_icp_slam            # icp-slam/icp-slam_demo_classic.ini as shipped
    command: [../adapters/mrpt/mrpt_slam, --algorithm, icp]
    iterations: 2
  - name: mrpt_rbpf_slam           # rbpf-slam/gridmapping_intel.ini as shipped
    command: [../adapters/mrpt/mrpt_slam, --algorithm, rbpf]
    iterations: 2
  - name: mrpt_rbpf_slam_odomnoise
    # The same INI with an odometry noise model that covers this log's odometry error: MRPT's
    # default Gaussian model (CActionRobotMovement2D::TMotionModelOptions: minStdXY 1 cm,
    # minStdPHI 0.2 deg, a1 0.01 m/m, a4 0.05 deg/deg) is far tighter than the raw Intel
    # odometry's error between scans (median 5 cm / 2.6 deg, p95 13 cm / 7 deg), so no particle
    # is drawn near the true pose. MRPT's apps take the model from the rawlog; the adapter
    # reads it from its [adapter_motion_model] section.
    command: [../adapters/mrpt/mrpt_slam, --algorithm, rbpf]
    iterations: 2
    parameters:
      ini:
        adapter_motion_model: {a1: 0.1, a4: 0.1, minStdXY: 0.05, minStdPHI_deg: 3.0}
  - name: mrpt_graph_slam          # graphslam-engine/laser_odometry.ini, ICP-criteria deciders
    command: [../adapters/mrpt/mrpt_slam, --algorithm, graph]
  - name: odom_slam
    builtin: odom_slam
  - name: hector_slam
    builtin: hector_slam
  - name: tiny_slam
    builtin: tiny_slam
  - name: gmapping_slam
    builtin: gmapping_slam
