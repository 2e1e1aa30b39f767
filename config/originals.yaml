# The original SLAMs of the paper, built from their authors' sources (adapters/<name>/, pinned
# upstream commits; scripts/setup-env.sh builds them), run through `command:` exactly as a user's
# SLAM, each beside its built-in re-implementation and odometry. Pairs are named
# <method> (the original) beside <method>_slam (slam_bench's built-in).
#   ./scripts/setup-env.sh        # builds the originals (cached under ~/.cache/slam_bench)
#   slam-bench orchestrate config/originals.yaml --output results-originals
# The originals run with their own configuration files and defaults (each adapter's README says
# which); `parameters:` overrides single keys, and a key the original does not read is a
# start-up error. tinySLAM and vinySLAM match scans by Monte Carlo and GMapping is a particle
# filter: 3 iterations each, seeded with the iteration (slam_bench passes `seed`), as the
# built-ins in config/default.yaml.
iterations: 3
jobs: 2
rate: 0            # lockstep: every adapter answers each scan with one pose stamped with it
domain_base: 40

sequences:
  - name: synthetic-stata
    synthetic: {length: 100, seed: 1}

algorithms:
  - name: odom_slam
    builtin: odom_slam
    iterations: 1
  - name: tiny                     # slam-constructor's tinySLAM: slams/tiny_slam_base.properties
    command: [../adapters/slam_constructor/slam_constructor_slam, --algorithm, tiny]
  - name: tiny_slam
    builtin: tiny_slam
  - name: viny                     # slam-constructor's vinySLAM: slams/viny_slam_base.properties
    command: [../adapters/slam_constructor/slam_constructor_slam, --algorithm, viny]
  - name: viny_slam
    builtin: viny_slam
  - name: gmapping                 # openslam_gmapping with slam_gmapping's defaults (30 particles)
    command: [../adapters/gmapping/gmapping_slam]
  - name: gmapping_slam
    builtin: gmapping_slam
  - name: hector                   # hector_slam_lib with mapping_default.launch's values
    command: [../adapters/hector/hector_slam]
    iterations: 1                  # deterministic (no random draws, no odometry)
  - name: hector_slam
    builtin: hector_slam
    iterations: 1
