"""MRPT's SLAMs as external `command:` SLAMs through the orchestrator (adapters/mrpt): ICP-SLAM
and RBPF grid mapping run a short synthetic sequence end to end and beat odometry; a bad INI
path and a key MRPT does not read are failed runs whose reason is the node's one line.
Real processes, real DDS (domains 66-67)."""

from __future__ import annotations

from pathlib import Path

import pytest
from adapter_runs import assert_beats_odometry, assert_refused_at_start, entry, run_adapters
from mrpt_adapter import EXECUTABLE, needs_mrpt

pytestmark = [pytest.mark.e2e, needs_mrpt]

DOMAIN_BASE = 66  # this file's ROS_DOMAIN_IDs: 66..67


def _command(algorithm: str) -> list[str]:
    return [str(EXECUTABLE), "--algorithm", algorithm]


def test_mrpt_slams_beat_odometry_and_bad_ini_is_a_failed_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    algorithms = [
        entry("icp", _command("icp")),
        entry("rbpf", _command("rbpf")),
        entry("bad_path", _command("icp"), ini_file="icp-slam/no-such-file.ini"),
        entry("bad_key", _command("rbpf"), ini={"MappingApplication": {"sampleSise": 5}}),
    ]
    bench = run_adapters(tmp_path, monkeypatch, DOMAIN_BASE, algorithms)
    assert_beats_odometry(bench, "icp")
    assert_beats_odometry(bench, "rbpf")
    assert_refused_at_start(bench, "bad_path", "ini_file 'icp-slam/no-such-file.ini': no such file")
    assert_refused_at_start(
        bench,
        "bad_key",
        "ini.MappingApplication.sampleSise: MRPT's CMetricMapBuilderRBPF does not read key "
        "'sampleSise' in section [MappingApplication] (did you mean 'sampleSize'?)",
    )
