"""cartographer_slam end to end through the harness (player, recorder, evaluator, real ROS
processes) on a short synthetic sequence: the run finishes ok, its ATE beats dead reckoning,
the final map (the submaps assembled at their optimised poses) is written, and its final
trajectory (docs/slam-contract.md §4.3) is recorded and scored beside the per-scan one."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from builtin_runs import odometry_ate, prepare_benchmark

from slam_bench.datasets.tum import read_tum
from slam_bench.orchestration.matrix import expand, with_domain
from slam_bench.orchestration.run import execute_run
from slam_bench.protocol import FINAL_TRAJECTORY_SECTION
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAIN = 72  # this file's ROS_DOMAIN_ID (72..75 are cartographer's)
LIMITS: dict[str, float] = {
    "startup_timeout_s": 90,
    "stall_timeout_sim_s": 30,
    "wall_timeout_s": 300,
    "final_map_grace_s": 20,
}  # generous: 2 shared cores, numba compiles on a fresh tree


def test_cartographer_node_through_the_harness(tmp_path: Path) -> None:
    cfg, prep, _ = prepare_benchmark(tmp_path, ["cartographer_slam"], limits=LIMITS)
    entry = next(iter(expand(cfg, prep, tmp_path)))
    result = execute_run(with_domain(entry.spec, DOMAIN))
    assert result.status == layout.STATUS_OK, result.reason
    odom_ate = odometry_ate(entry.spec.sequence)
    slam_ate = result.metrics["ate_rmse"]
    assert slam_ate is not None and slam_ate < odom_ate, (slam_ate, odom_ate)
    assert Path(result.dir, layout.FINAL_MAP_PGM).is_file()
    # the final trajectory: one pose per scan, at the same stamps, scored with the same metrics
    per_scan = read_tum(Path(result.dir, layout.TRAJECTORY))
    final = read_tum(Path(result.dir, layout.FINAL_TRAJECTORY))
    assert sorted(final.stamps.tolist()) == sorted(per_scan.stamps.tolist())
    scored = result.metrics[FINAL_TRAJECTORY_SECTION]
    assert scored is not None and scored["ate_rmse"] is not None, result.metrics["notes"]
    assert scored["ate_rmse"] < odom_ate and scored["rpe"] is not None
    assert scored["ate_rmse"] != slam_ate  # its own figures, not a copy of the per-scan ones
    run_json = json.loads(Path(result.dir, layout.RUN_JSON).read_text())
    assert run_json["recorder"]["final_trajectory_poses"] == len(final)
