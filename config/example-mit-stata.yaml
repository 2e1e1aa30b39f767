# The paper's setup (Filatov et al. 2017) on one MIT Stata Center bag (ROS 1, not shipped:
# download it, e.g. 2012-04-06-11-15-29.bag, next to this file or give an absolute path).
# The preset knows the Stata layout: laser /base_scan, odometry from TF odom_combined ->
# base_link (fallback /base_odometry/odom), laser frame base_laser_link. The Stata ground
# truth is a separate TUM file per bag; give it as 'reference' for the RMSE.
iterations: 5
jobs: 2
rate: 1                      # real time, as the paper replayed the bags

sequences:
  - name: stata-2012-04-06
    path: 2012-04-06-11-15-29.bag
    preset: mit_stata
    reference: 2012-04-06-11-15-29.tum
    # start_offset: 0        # seconds into the bag
    # duration: 300          # seconds of it (default: to the end)

algorithms:
  - name: tiny_slam
    builtin: tiny_slam
    parameters:
      resolution: 0.05       # same map resolution for every algorithm
  - name: hector_slam
    builtin: hector_slam
    parameters:
      resolution: 0.05
