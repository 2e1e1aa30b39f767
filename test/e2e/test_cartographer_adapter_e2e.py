"""The original Cartographer (the C++ library, run as cartographer_node runs it) as an external
`command:` SLAM through the orchestrator (adapters/cartographer): it runs a short synthetic
sequence end to end, beats odometry with its per-scan poses and with the final optimised
trajectory it publishes; a key its configuration does not have and a configuration file that
does not exist are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 16-17)."""

from __future__ import annotations

from pathlib import Path

import pytest
from adapter_runs import assert_beats_odometry, assert_refused_at_start, entry, run_adapters
from original_adapters import executable, needs_build_tools, needs_cartographer_packages

from slam_bench.datasets.tum import read_tum
from slam_bench.protocol import FINAL_TRAJECTORY_SECTION
from slam_bench.results import layout

pytestmark = [pytest.mark.e2e, needs_build_tools, needs_cartographer_packages]

DOMAIN_BASE = 16  # this file's ROS_DOMAIN_IDs: 16..17
COMMAND = [str(executable("cartographer"))]


def test_cartographer_original_beats_odometry_and_bad_configurations_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    algorithms = [
        entry("cartographer", COMMAND),
        entry("bad_key", COMMAND, **{"TRAJECTORY_BUILDER_2D.min_rang": 0.3}),
        entry("bad_file", COMMAND, configuration_basename="missing.lua"),
    ]
    bench = run_adapters(
        tmp_path, monkeypatch, DOMAIN_BASE, algorithms, wall_timeout_s=300, final_map_grace_s=20
    )
    run_dir = assert_beats_odometry(bench, "cartographer")
    # the final trajectory: every scan, at the same stamps, scored on its own
    per_scan = read_tum(run_dir / layout.TRAJECTORY)
    final = read_tum(run_dir / layout.FINAL_TRAJECTORY)
    assert sorted(final.stamps.tolist()) == sorted(per_scan.stamps.tolist())
    scored = bench.runs["cartographer"]["metrics"][FINAL_TRAJECTORY_SECTION]
    assert scored is not None and scored["ate_rmse"] < bench.odometry_ate, scored
    assert_refused_at_start(
        bench,
        "bad_key",
        "cartographer_node: slam_bench_2d.lua: parameter 'TRAJECTORY_BUILDER_2D.min_rang': "
        "not a key of the configuration",
    )
    assert_refused_at_start(
        bench, "bad_file", "cartographer_node: missing.lua: File 'missing.lua' was not found."
    )
