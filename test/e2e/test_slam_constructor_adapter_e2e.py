"""slam-constructor's original tinySLAM and vinySLAM as external `command:` SLAMs through the
orchestrator (adapters/slam_constructor): both run a short synthetic sequence end to end and
beat odometry; a missing properties file, a property the original does not read and a value it
refuses are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 12-13)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from builtin_runs import odometry_ate
from orchestrate_helpers import pin_domains, write_config
from original_adapters import executable, needs_build_tools

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.prepare import prepare_sequence
from slam_bench.results import layout

pytestmark = [pytest.mark.e2e, needs_build_tools]

DOMAIN_BASE = 12  # this file's ROS_DOMAIN_IDs: 12..13


def _original(name: str, algorithm: str, **parameters: object) -> dict:
    return {
        "name": name,
        "command": [str(executable("slam_constructor")), "--algorithm", algorithm],
        "parameters": parameters,
    }


def test_tiny_and_viny_originals_beat_odometry_and_bad_configs_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": {
            "startup_timeout_s": 60,
            "stall_timeout_sim_s": 20,
            "wall_timeout_s": 240,
            "final_map_grace_s": 3,
        },
        "sequences": [{"name": "synth", "synthetic": {"seed": 2, "length": 12}}],
        "algorithms": [
            _original("tiny", "tiny"),
            _original("viny", "viny"),
            _original("bad_file", "tiny", config_file="slams/no-such.properties"),
            _original("bad_key", "viny", properties={"slam": {"mapping": {"blurr": 0.2}}}),
            _original("bad_value", "tiny", properties={"slam": {"scmtch": {"type": "MCX"}}}),
        ],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    cfg = load_config(write_config(tmp_path, doc))
    orchestrate(cfg, out, out=text, report=False)
    runs = {r["algorithm"]: r for r in json.loads((out / layout.RESULTS_JSON).read_text())["runs"]}
    prepared = prepare_sequence(cfg.sequences[0], out)  # already there: reused
    assert prepared.spec is not None
    baseline = odometry_ate(prepared.spec)
    for name in ("tiny", "viny"):
        run = runs[name]
        assert run["status"] == layout.STATUS_OK, (name, run["reason"], text.getvalue())
        assert run["metrics"]["ate_rmse"] < baseline, (name, run["metrics"]["ate_rmse"], baseline)
        run_dir = out / run["dir"]
        played = json.loads((run_dir / layout.RUN_JSON).read_text())["player"]
        assert played["scans_timed_out"] == 0  # one pose per scan, matched by stamp (lockstep)
        assert (run_dir / layout.TRAJECTORY).read_text().count("\n") == played["scans_published"]
        assert run["metrics"]["occupied_proportion"] > 0  # the original's grid was published
    for name in ("bad_file", "bad_key", "bad_value"):
        assert runs[name]["status"] == layout.STATUS_FAILED, (name, runs[name])
        assert "exited with code 2" in runs[name]["reason"], runs[name]["reason"]
    assert "config_file 'slams/no-such.properties': no such file" in runs["bad_file"]["reason"]
    assert (
        "properties.slam.mapping.blurr: slam-constructor does not read property "
        "'slam/mapping/blurr' with viny_slam_base.properties (did you mean 'slam/mapping/blur'?)"
    ) in runs["bad_key"]["reason"]
    assert (
        "tiny_slam_base.properties: slam-constructor refused the configuration: "
        "Unknown scan matcher type: MCX"
    ) in runs["bad_value"]["reason"]
