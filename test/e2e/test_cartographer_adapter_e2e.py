"""The original Cartographer (the C++ library, run as cartographer_node runs it) as an external
`command:` SLAM through the orchestrator (adapters/cartographer): it runs a short synthetic
sequence end to end, beats odometry with its per-scan poses and with the final optimised
trajectory it publishes; a key its configuration does not have and a configuration file that
does not exist are failed runs whose reason is the node's one line. Real processes, real DDS
(domains 16-17)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from builtin_runs import odometry_ate
from orchestrate_helpers import pin_domains, write_config
from original_adapters import executable, needs_build_tools, needs_cartographer_packages

from slam_bench.datasets.tum import read_tum
from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.prepare import prepare_sequence
from slam_bench.protocol import FINAL_TRAJECTORY_SECTION
from slam_bench.results import layout

pytestmark = [pytest.mark.e2e, needs_build_tools, needs_cartographer_packages]

DOMAIN_BASE = 16  # this file's ROS_DOMAIN_IDs: 16..17


def _cartographer(name: str, **parameters: object) -> dict:
    return {
        "name": name,
        "command": [str(executable("cartographer"))],
        "parameters": parameters,
    }


def test_cartographer_original_beats_odometry_and_bad_configurations_are_failed_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": {
            "startup_timeout_s": 60,
            "stall_timeout_sim_s": 20,
            "wall_timeout_s": 300,
            "final_map_grace_s": 20,
        },
        "sequences": [{"name": "synth", "synthetic": {"seed": 2, "length": 12}}],
        "algorithms": [
            _cartographer("cartographer"),
            _cartographer("bad_key", **{"TRAJECTORY_BUILDER_2D.min_rang": 0.3}),
            _cartographer("bad_file", configuration_basename="missing.lua"),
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
    run = runs["cartographer"]
    assert run["status"] == layout.STATUS_OK, (run["reason"], text.getvalue())
    assert run["metrics"]["ate_rmse"] < baseline, (run["metrics"]["ate_rmse"], baseline)
    run_dir = out / run["dir"]
    played = json.loads((run_dir / layout.RUN_JSON).read_text())["player"]
    assert played["scans_timed_out"] == 0  # every scan answered before the next (lockstep)
    per_scan = read_tum(run_dir / layout.TRAJECTORY)
    assert len(per_scan.stamps) == played["scans_published"]
    # the final trajectory: every scan, at the same stamps, scored on its own
    final = read_tum(run_dir / layout.FINAL_TRAJECTORY)
    assert sorted(final.stamps.tolist()) == sorted(per_scan.stamps.tolist())
    scored = run["metrics"][FINAL_TRAJECTORY_SECTION]
    assert scored is not None and scored["ate_rmse"] < baseline, (scored, baseline)
    assert run["metrics"]["occupied_proportion"] > 0  # occupancy_grid_node's map was published
    for name in ("bad_key", "bad_file"):
        assert runs[name]["status"] == layout.STATUS_FAILED, (name, runs[name])
        assert "exited with code 2" in runs[name]["reason"], runs[name]["reason"]
    assert (
        "cartographer_node: slam_bench_2d.lua: parameter 'TRAJECTORY_BUILDER_2D.min_rang': "
        "not a key of the configuration"
    ) in runs["bad_key"]["reason"]
    assert (
        "cartographer_node: missing.lua: File 'missing.lua' was not found."
        in runs["bad_file"]["reason"]
    )
