"""The original GMapping (openslam_gmapping, run as slam_gmapping runs it) as an external
`command:` SLAM through the orchestrator (adapters/gmapping): it runs a short synthetic
sequence end to end and beats odometry; a parameter slam_gmapping does not have and a value of
the wrong type are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 14-15)."""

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

DOMAIN_BASE = 14  # this file's ROS_DOMAIN_IDs: 14..15


def _gmapping(name: str, **parameters: object) -> dict:
    return {"name": name, "command": [str(executable("gmapping"))], "parameters": parameters}


def test_gmapping_original_beats_odometry_and_bad_parameters_are_failed_runs(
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
            _gmapping("gmapping"),
            _gmapping("bad_key", partcles=10),
            _gmapping("bad_value", particles="many"),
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
    run = runs["gmapping"]
    assert run["status"] == layout.STATUS_OK, (run["reason"], text.getvalue())
    assert run["metrics"]["ate_rmse"] < baseline, (run["metrics"]["ate_rmse"], baseline)
    run_dir = out / run["dir"]
    played = json.loads((run_dir / layout.RUN_JSON).read_text())["player"]
    assert played["scans_timed_out"] == 0  # one pose per scan, matched by stamp (lockstep)
    assert (run_dir / layout.TRAJECTORY).read_text().count("\n") == played["scans_published"]
    assert run["metrics"]["occupied_proportion"] > 0  # slam_gmapping's map was published
    for name in ("bad_key", "bad_value"):
        assert runs[name]["status"] == layout.STATUS_FAILED, (name, runs[name])
        assert "exited with code 2" in runs[name]["reason"], runs[name]["reason"]
    assert (
        "slam_gmapping: parameter 'partcles': not a parameter of this adapter "
        "(did you mean 'particles'?)"
    ) in runs["bad_key"]["reason"]
    assert (
        "slam_gmapping: parameter 'particles': 'many' is not an integer"
        in runs["bad_value"]["reason"]
    )
