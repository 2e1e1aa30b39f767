"""viny_slam end to end through the harness (player, recorder, evaluator, real ROS processes)
on a short synthetic sequence: the run must finish ok, publish a map, and its ATE must beat
dead reckoning on the same sequence."""

from __future__ import annotations

from pathlib import Path

import pytest
from builtin_runs import odometry_ate, prepare_benchmark

from slam_bench.orchestration.matrix import expand, with_domain
from slam_bench.orchestration.run import execute_run
from slam_bench.results import layout

pytestmark = pytest.mark.e2e
DOMAIN = 68  # this file's ROS_DOMAIN_ID


def test_viny_node_beats_odometry(tmp_path: Path) -> None:
    cfg, prep, _ = prepare_benchmark(tmp_path, ["viny_slam"])
    entry = next(iter(expand(cfg, prep, tmp_path)))
    result = execute_run(with_domain(entry.spec, DOMAIN))
    assert result.status == layout.STATUS_OK, result.reason
    slam = result.metrics["ate_rmse"]
    odom = odometry_ate(entry.spec.sequence)
    assert slam is not None and slam < odom, (slam, odom)
    assert Path(result.dir, layout.FINAL_MAP_PGM).is_file()
