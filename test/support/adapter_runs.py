"""What the end-to-end tests of the adapters (adapters/<name>/, external `command:` SLAMs) share:
a short benchmark of an adapter's entries through the real orchestrator, and the checks every
adapter must pass: a good configuration runs end to end and beats odometry, a bad one is a failed
run whose reason is the node's one line (exit code 2, before it subscribes to anything)."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from builtin_runs import odometry_ate
from orchestrate_helpers import pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.orchestration.prepare import prepare_sequence
from slam_bench.results import layout

LIMITS = {
    "startup_timeout_s": 60,
    "stall_timeout_sim_s": 20,
    "wall_timeout_s": 240,
    "final_map_grace_s": 3,
}
SEQUENCE = {"name": "synth", "synthetic": {"seed": 2, "length": 12}}


def entry(name: str, command: list[str], **parameters: object) -> dict[str, Any]:
    """An algorithm entry of the config: the adapter's command and its ROS parameters."""
    return {"name": name, "command": command, "parameters": parameters}


@dataclass
class AdapterBenchmark:
    runs: dict[str, dict[str, Any]]  # results.json's runs by algorithm
    out: Path
    log: str  # orchestrate's output
    odometry_ate: float  # the sequence's odometry's ATE RMSE, the bar to beat


def run_adapters(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    domain_base: int,
    algorithms: list[dict[str, Any]],
    **limits: float,
) -> AdapterBenchmark:
    """One iteration of each entry on the short synthetic sequence, two jobs at a time."""
    pin_domains(monkeypatch, domain_base)
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": {**LIMITS, **limits},
        "sequences": [SEQUENCE],
        "algorithms": algorithms,
    }
    out = tmp_path / "out"
    text = io.StringIO()
    cfg = load_config(write_config(tmp_path, doc))
    orchestrate(cfg, out, out=text, report=False)
    results = json.loads((out / layout.RESULTS_JSON).read_text())["runs"]
    prepared = prepare_sequence(cfg.sequences[0], out)  # already there: reused
    assert prepared.spec is not None
    return AdapterBenchmark(
        {r["algorithm"]: r for r in results}, out, text.getvalue(), odometry_ate(prepared.spec)
    )


def assert_beats_odometry(bench: AdapterBenchmark, name: str) -> Path:
    """The run is ok, better than odometry, answered every scan with one pose, published a map;
    its folder."""
    run = bench.runs[name]
    assert run["status"] == layout.STATUS_OK, (name, run["reason"], bench.log)
    ate = run["metrics"]["ate_rmse"]
    assert ate < bench.odometry_ate, (name, ate, bench.odometry_ate)
    run_dir = bench.out / run["dir"]
    played = json.loads((run_dir / layout.RUN_JSON).read_text())["player"]
    assert played["scans_timed_out"] == 0  # one pose per scan, matched by stamp (lockstep)
    assert (run_dir / layout.TRAJECTORY).read_text().count("\n") == played["scans_published"]
    assert run["metrics"]["occupied_proportion"] > 0  # the original's map was published
    return run_dir


def assert_refused_at_start(bench: AdapterBenchmark, name: str, message: str) -> None:
    """The run failed because the node refused its configuration with `message`."""
    run = bench.runs[name]
    assert run["status"] == layout.STATUS_FAILED, (name, run)
    assert "exited with code 2" in run["reason"], run["reason"]
    assert message in run["reason"], run["reason"]
