"""The original GMapping (openslam_gmapping, run as slam_gmapping runs it) as an external
`command:` SLAM through the orchestrator (adapters/gmapping): it runs a short synthetic
sequence end to end and beats odometry; a parameter slam_gmapping does not have and a value of
the wrong type are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 14-15)."""

from __future__ import annotations

from pathlib import Path

import pytest
from adapter_runs import assert_beats_odometry, assert_refused_at_start, entry, run_adapters
from original_adapters import executable, needs_build_tools

pytestmark = [pytest.mark.e2e, needs_build_tools]

DOMAIN_BASE = 14  # this file's ROS_DOMAIN_IDs: 14..15
COMMAND = [str(executable("gmapping"))]


def test_gmapping_original_beats_odometry_and_bad_parameters_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    algorithms = [
        entry("gmapping", COMMAND),
        entry("bad_key", COMMAND, partcles=10),
        entry("bad_value", COMMAND, particles="many"),
    ]
    bench = run_adapters(tmp_path, monkeypatch, DOMAIN_BASE, algorithms)
    assert_beats_odometry(bench, "gmapping")
    assert_refused_at_start(
        bench,
        "bad_key",
        "slam_gmapping: parameter 'partcles': not a parameter of this adapter "
        "(did you mean 'particles'?)",
    )
    assert_refused_at_start(
        bench, "bad_value", "slam_gmapping: parameter 'particles': 'many' is not an integer"
    )
