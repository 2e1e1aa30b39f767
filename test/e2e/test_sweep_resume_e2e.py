"""A sweep through the real orchestrator: its variants run as ordinary algorithms, and with
--resume a widened sweep runs only the variants it did not have (the finished ones are reused,
their run folders untouched)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

DOMAIN_BASE = 2  # this file's ROS_DOMAIN_IDs: 2..3

LIMITS = {"startup_timeout_s": 30, "stall_timeout_sim_s": 10, "wall_timeout_s": 120}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def _doc(resolutions: list[float]) -> dict:
    return {
        "iterations": 1,
        "jobs": 2,
        "limits": LIMITS,
        "sequences": [{"name": "short", "synthetic": {"length": 3, "seed": 2}}],
        "algorithms": [
            {"name": "odom", "builtin": "odom_slam", "sweep": {"resolution": resolutions}}
        ],
    }


def _runs(out: Path) -> dict[str, dict]:
    results = json.loads((out / layout.RESULTS_JSON).read_text())
    return {r["algorithm"]: r for r in results["runs"]}


@pytest.mark.e2e
def test_a_widened_sweep_runs_only_its_new_variants(tmp_path: Path) -> None:
    out = tmp_path / "out"
    text = io.StringIO()
    cfg = load_config(write_config(tmp_path / "a", _doc([0.05, 0.1])))
    assert orchestrate(cfg, out, out=text, report=False) == 0, text.getvalue()
    first = _runs(out)
    assert sorted(first) == ["odom__resolution-0.05", "odom__resolution-0.1"]
    assert all(r["status"] == "ok" for r in first.values()), text.getvalue()
    run_json = {a: out / r["dir"] / layout.RUN_JSON for a, r in first.items()}
    stamps = {a: p.stat().st_mtime_ns for a, p in run_json.items()}
    spec = json.loads(run_json["odom__resolution-0.1"].read_text())["spec"]["algorithm"]
    assert spec["parameters"] == {"resolution": 0.1}
    # the SLAM ran with the swept value: its map has that many metres per cell
    map_yaml = (out / first["odom__resolution-0.1"]["dir"] / layout.FINAL_MAP_YAML).read_text()
    assert "resolution: 0.1" in map_yaml

    text = io.StringIO()
    wide = load_config(write_config(tmp_path / "b", _doc([0.05, 0.1, 0.2])))
    assert orchestrate(wide, out, resume=True, out=text, report=True) == 0, text.getvalue()
    second = _runs(out)
    assert sorted(second) == [*sorted(first), "odom__resolution-0.2"]
    assert [(a, r["status"], r["reused"]) for a, r in sorted(second.items())] == [
        ("odom__resolution-0.05", "ok", True),
        ("odom__resolution-0.1", "ok", True),
        ("odom__resolution-0.2", "ok", False),
    ], text.getvalue()
    assert {a: p.stat().st_mtime_ns for a, p in run_json.items()} == stamps  # not rerun
    assert text.getvalue().count("reused (--resume)") == 2
    index = (out / layout.REPORT_DIR / "index.html").read_text()
    assert 'id="sweeps"' in index and "resolution" in index
