"""slam-constructor's original tinySLAM and vinySLAM as external `command:` SLAMs through the
orchestrator (adapters/slam_constructor): both run a short synthetic sequence end to end and
beat odometry; a missing properties file, a property the original does not read and a value it
refuses are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 12-13)."""

from __future__ import annotations

from pathlib import Path

import pytest
from adapter_runs import assert_beats_odometry, assert_refused_at_start, entry, run_adapters
from original_adapters import executable, needs_build_tools

pytestmark = [pytest.mark.e2e, needs_build_tools]

DOMAIN_BASE = 12  # this file's ROS_DOMAIN_IDs: 12..13


def _command(algorithm: str) -> list[str]:
    return [str(executable("slam_constructor")), "--algorithm", algorithm]


def test_tiny_and_viny_originals_beat_odometry_and_bad_configs_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    tiny, viny = _command("tiny"), _command("viny")
    algorithms = [
        entry("tiny", tiny),
        entry("viny", viny),
        entry("bad_file", tiny, config_file="slams/no-such.properties"),
        entry("bad_key", viny, properties={"slam": {"mapping": {"blurr": 0.2}}}),
        entry("bad_value", tiny, properties={"slam": {"scmtch": {"type": "MCX"}}}),
    ]
    bench = run_adapters(tmp_path, monkeypatch, DOMAIN_BASE, algorithms)
    assert_beats_odometry(bench, "tiny")
    assert_beats_odometry(bench, "viny")
    assert_refused_at_start(
        bench, "bad_file", "config_file 'slams/no-such.properties': no such file"
    )
    assert_refused_at_start(
        bench,
        "bad_key",
        "properties.slam.mapping.blurr: slam-constructor does not read property "
        "'slam/mapping/blurr' with viny_slam_base.properties (did you mean 'slam/mapping/blur'?)",
    )
    assert_refused_at_start(
        bench,
        "bad_value",
        "tiny_slam_base.properties: slam-constructor refused the configuration: "
        "Unknown scan matcher type: MCX",
    )
