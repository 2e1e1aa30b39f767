"""Three built-in SLAMs (odom_slam and the scan matchers tiny_slam and hector_slam) end to end
through the harness (player, recorder, evaluator, real ROS processes) on the large-motion
synthetic variant (an old ~1 Hz log): each run finishes ok and ends no worse than dead reckoning
on the same sequence. gmapping_slam, viny_slam and cartographer_slam are not run on it here (see
test_large_motion.py)."""

from __future__ import annotations

import pytest
from builtin_runs import odometry_ate, prepare_benchmark

from slam_bench.datasets.synthetic.options import LARGE_MOTION
from slam_bench.orchestration.matrix import expand, with_domain
from slam_bench.orchestration.run import execute_run
from slam_bench.results import layout

pytestmark = pytest.mark.e2e

DOMAINS = {"odom_slam": 76, "tiny_slam": 77, "hector_slam": 78}  # this file's ROS_DOMAIN_IDs


@pytest.fixture(scope="module")
def prepared(tmp_path_factory: pytest.TempPathFactory):
    return prepare_benchmark(
        tmp_path_factory.mktemp("e2e_large_motion"),
        list(DOMAINS),
        synthetic=LARGE_MOTION,
        name="large-motion",
    )


@pytest.mark.parametrize("algorithm", list(DOMAINS))
def test_no_worse_than_odometry(prepared, algorithm: str, monkeypatch) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    cfg, prep, out = prepared
    entry = next(e for e in expand(cfg, prep, out) if e.spec.algorithm.name == algorithm)
    result = execute_run(with_domain(entry.spec, DOMAINS[algorithm]))
    assert result.status == layout.STATUS_OK, result.reason
    slam = result.metrics["ate_rmse"]
    odom = odometry_ate(entry.spec.sequence)
    assert odom > 1.0  # the variant's odometry drifts: there is something to correct
    # odom_slam is the odometry at the scan stamps: equal up to pairing, hence the 1 %
    assert slam is not None and slam <= 1.01 * odom, (slam, odom)
