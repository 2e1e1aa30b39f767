"""The original Hector SLAM (hector_slam_lib, run as hector_mapping runs it) as an external
`command:` SLAM through the orchestrator (adapters/hector): it runs a short synthetic sequence
end to end and beats odometry; a parameter hector_mapping does not have and a value of the wrong
type are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 58-59)."""

from __future__ import annotations

from pathlib import Path

import pytest
from adapter_runs import assert_beats_odometry, assert_refused_at_start, entry, run_adapters
from original_adapters import executable, needs_build_tools

pytestmark = [pytest.mark.e2e, needs_build_tools]

DOMAIN_BASE = 58  # this file's ROS_DOMAIN_IDs: 58..59
COMMAND = [str(executable("hector"))]


def test_hector_original_beats_odometry_and_bad_parameters_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    algorithms = [
        entry("hector", COMMAND),
        entry("bad_key", COMMAND, map_resoluton=0.1),
        entry("bad_value", COMMAND, map_size="big"),
    ]
    bench = run_adapters(tmp_path, monkeypatch, DOMAIN_BASE, algorithms)
    assert_beats_odometry(bench, "hector")
    assert_refused_at_start(
        bench,
        "bad_key",
        "hector_mapping: parameter 'map_resoluton': not a parameter of this adapter "
        "(did you mean 'map_resolution'?)",
    )
    assert_refused_at_start(
        bench, "bad_value", "hector_mapping: parameter 'map_size': 'big' is not an integer"
    )
