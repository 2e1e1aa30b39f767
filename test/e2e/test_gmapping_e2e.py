"""gmapping_slam end to end through the harness (player, recorder, evaluator, real ROS
processes) on a short synthetic sequence: the run must finish ok, beat dead reckoning, write
its map, and report its peak memory; two iterations get different seeds."""

from __future__ import annotations

from pathlib import Path

import pytest
from builtin_runs import odometry_ate, prepare_benchmark

from slam_bench.orchestration.matrix import expand, with_domain
from slam_bench.orchestration.run import execute_run
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAINS = (64, 65)  # this file's ROS_DOMAIN_IDs, one per iteration


@pytest.fixture(scope="module")
def prepared(tmp_path_factory: pytest.TempPathFactory):
    return prepare_benchmark(
        tmp_path_factory.mktemp("e2e-gmapping"), ["gmapping_slam"], iterations=2
    )


def test_gmapping_node_through_the_harness(prepared) -> None:
    cfg, prep, out = prepared
    entries = [e for e in expand(cfg, prep, out) if e.spec.algorithm.name == "gmapping_slam"]
    assert len({e.spec.seed for e in entries}) == 2  # iterations get their own seeds
    trajectories = []
    for entry, domain in zip(entries, DOMAINS):
        result = execute_run(with_domain(entry.spec, domain))
        assert result.status == layout.STATUS_OK, result.reason
        slam = result.metrics["ate_rmse"]
        odom = odometry_ate(entry.spec.sequence)
        assert slam is not None and slam < odom, (slam, odom)
        assert Path(result.dir, layout.FINAL_MAP_PGM).is_file()
        assert (result.resources.get("peak_rss_bytes") or 0) > 0
        trajectories.append(Path(result.dir, layout.TRAJECTORY).read_text())
    # the seed reaches the node: the two iterations' filters drew differently
    assert trajectories[0] != trajectories[1]
