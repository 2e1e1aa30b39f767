# The real laser logs shipped in ../shared/datasets (see its README), with the built-in SLAMs.
#   slam-bench orchestrate config/real-datasets.yaml --output results-real
# intel-raw-part: raw Intel Research Lab log (CARMEN, log order with 265 steps back in time),
#   evaluated with the Kümmerle relations of the full log (1030 apply).
# intel: 910 scans with a GMapping-corrected reference (approximate): ATE and relations.
# ccny-demo: a laser-only bag with corrupt index records: map metrics only, and no odometry,
#   so odom_slam is meaningless there (hector_slam matches scans without odometry).
iterations: 2
jobs: 2
rate: 0

sequences:
  - name: intel-raw-part
    path: ../../shared/datasets/intel-raw-part/intel-raw-part.clf
    relations: ../../shared/datasets/intel/intel.relations
  - name: intel
    path: ../../shared/datasets/intel          # the folder: .clf + reference .tum + .relations

algorithms:
  - odom_slam
  - tiny_slam
  - hector_slam
