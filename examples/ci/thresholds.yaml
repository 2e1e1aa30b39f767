# What the gate fails a pull request on (docs/compare.md §3). Trajectory and map errors are
# deterministic enough per seed for tight limits; CPU time and latency depend on the CI
# machine's load, so they get wide limits and must also be significant.
thresholds:
  - metric: ate_rmse
    relative: 0.10           # more than 10 % worse fails ...
    absolute: 0.002          # ... unless within 2 mm (near-zero errors wobble by more than 10 %)
  - metric: occupied_proportion
    relative: 0.10
    absolute: 0.001
  - metric: ok_fraction      # a run that fails where the baseline's did not
    absolute: 0
  - metric: cpu_seconds
    relative: 0.5
    significant: true
  - metric: per_scan_latency_ms.median
    relative: 0.5
    significant: true
