"""MRPT's SLAMs as external `command:` SLAMs through the orchestrator (adapters/mrpt): ICP-SLAM
and RBPF grid mapping run a short synthetic sequence end to end and beat odometry; a bad INI
path and a key MRPT does not read are failed runs whose reason is the node's one line.
Real processes, real DDS (domains 66-67)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from builtin_runs import odometry_ate
from mrpt_adapter import EXECUTABLE, needs_mrpt
from orchestrate_helpers import pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.prepare import prepare_sequence
from slam_bench.results import layout

pytestmark = [pytest.mark.e2e, needs_mrpt]

DOMAIN_BASE = 66


def _mrpt(name: str, algorithm: str, **parameters: object) -> dict:
    return {
        "name": name,
        "command": [str(EXECUTABLE), "--algorithm", algorithm],
        "parameters": parameters,
    }


def test_mrpt_slams_beat_odometry_and_bad_ini_is_a_failed_run(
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
            _mrpt("icp", "icp"),
            _mrpt("rbpf", "rbpf"),
            _mrpt("bad_path", "icp", ini_file="icp-slam/no-such-file.ini"),
            _mrpt("bad_key", "rbpf", ini={"MappingApplication": {"sampleSise": 5}}),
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
    for name in ("icp", "rbpf"):
        run = runs[name]
        assert run["status"] == layout.STATUS_OK, (name, run["reason"], text.getvalue())
        assert run["metrics"]["ate_rmse"] < baseline, (name, run["metrics"]["ate_rmse"], baseline)
        run_dir = out / run["dir"]
        played = json.loads((run_dir / layout.RUN_JSON).read_text())["player"]
        assert played["scans_timed_out"] == 0  # one pose per scan, matched by stamp (lockstep)
        assert (run_dir / layout.TRAJECTORY).read_text().count("\n") == played["scans_published"]
        assert run["metrics"]["occupied_proportion"] > 0  # MRPT's grid was published
    bad_path, bad_key = runs["bad_path"], runs["bad_key"]
    assert bad_path["status"] == bad_key["status"] == layout.STATUS_FAILED
    assert "exited with code 2" in bad_path["reason"]
    assert "ini_file 'icp-slam/no-such-file.ini': no such file" in bad_path["reason"]
    assert (
        "ini.MappingApplication.sampleSise: MRPT's CMetricMapBuilderRBPF does not read key "
        "'sampleSise' in section [MappingApplication] (did you mean 'sampleSize'?)"
    ) in bad_key["reason"]
