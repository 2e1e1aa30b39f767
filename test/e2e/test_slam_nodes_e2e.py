"""tiny_slam and hector_slam end to end through the harness (player, recorder, evaluator,
real ROS processes) on a short synthetic sequence: each run must finish ok and its ATE must
beat dead reckoning on the same sequence; neither publishes a final trajectory, so none is
recorded or scored (docs/slam-contract.md §4.3)."""

from __future__ import annotations

from pathlib import Path

import pytest
from builtin_runs import odometry_ate, prepare_benchmark

from slam_bench.orchestration.matrix import expand, with_domain
from slam_bench.orchestration.run import execute_run
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAINS = {"tiny_slam": 36, "hector_slam": 37}  # this file's ROS_DOMAIN_IDs


@pytest.fixture(scope="module")
def prepared(tmp_path_factory: pytest.TempPathFactory):
    return prepare_benchmark(tmp_path_factory.mktemp("e2e"), list(DOMAINS))


@pytest.mark.parametrize("algorithm", list(DOMAINS))
def test_node_beats_odometry(prepared, algorithm: str) -> None:
    cfg, prep, out = prepared
    entry = next(e for e in expand(cfg, prep, out) if e.spec.algorithm.name == algorithm)
    result = execute_run(with_domain(entry.spec, DOMAINS[algorithm]))
    assert result.status == layout.STATUS_OK, result.reason
    slam = result.metrics["ate_rmse"]
    odom = odometry_ate(entry.spec.sequence)
    assert slam is not None and slam < odom, (slam, odom)
    assert Path(result.dir, layout.FINAL_MAP_PGM).is_file()
    assert result.metrics["final_trajectory"] is None
    assert not Path(result.dir, layout.FINAL_TRAJECTORY).exists()
