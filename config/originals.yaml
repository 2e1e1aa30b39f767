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
# built-ins in config/default.yaml; Cartographer's background constraint search and
# optimisation make its runs differ with the machine's timing: 2 iterations of each.
# The whole matrix is long (hours on 2 cores: the long tour dominates); docs/originals.md has the
# figures and the commands that produced them. The real logs are in shared/datasets beside the
# clone (as config/real-datasets.yaml).
iterations: 3
jobs: 2
rate: 0            # lockstep: every adapter answers each scan with one pose stamped with it
domain_base: 40

limits:
  startup_timeout_s: 60      # the Cartographer node reads its configuration in a child first
  wall_timeout_s: 5400       # the long tour
  final_map_grace_s: 600     # at most: Cartographer's final optimisation first waits for the
                             # constraint searches it queued (minutes on a loaded 2-core machine)

sequences:
  - name: synthetic-stata    # the default sequence (6,147 scans, 40 Hz)
    synthetic: {length: 100, seed: 1}
  - name: synthetic-large-motion   # LARGE_MOTION: about 1 m / 17 degrees between scans
    synthetic: {rate: 0.9, speed: 2.0, acceleration: 1.5, max_turn_rate: 0.72,
                weave_amplitude: 0.1, weave_wavelength: 4.0, odom_rot_noise: 0.1,
                odom_trans_noise: 0.06}
  - name: synthetic-large-tour     # the large floor's corridors and loops, odometry drift raised
    synthetic:
      floor: large
      seed: 1
      length: 600                   # m of path
      rate: 5                       # scans per second
      odom_yaw_bias_deg_per_min: 6.0   # heading drift while moving (default 1)
      odom_rot_noise: 0.05          # rad per sqrt(rad) turned (default 0.01)
      odom_scale_error: 0.05        # relative distance error (default 0.02)
  - name: intel-raw-part           # the raw Intel log (5,505 scans), scored by its relations
    path: ../../shared/datasets/intel-raw-part/intel-raw-part.clf
    relations: ../../shared/datasets/intel/intel.relations
  - name: intel                    # 910 sparse scans with a reference trajectory
    path: ../../shared/datasets/intel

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
  - name: cartographer             # the library with its own Lua defaults (slam_bench_2d.lua)
    command: [../adapters/cartographer/cartographer_slam]
    iterations: 2
  - name: cartographer_slam
    builtin: cartographer_slam
    iterations: 2
