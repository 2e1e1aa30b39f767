"""The orchestrator end to end with real ROS processes: concurrent isolated runs, results.json,
the run index, and user errors caught before anything runs."""

from __future__ import annotations

import io
import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench.errors import ConfigError
from slam_bench.orchestration.config import load_config
from slam_bench.orchestration.orchestrate import orchestrate
from slam_bench.results import layout

REPO = Path(__file__).resolve().parents[2]
DOMAIN_BASE = 50  # this file's ROS_DOMAIN_IDs: 50..51

SHORT_LIMITS = {
    "startup_timeout_s": 30,
    "stall_timeout_sim_s": 10,
    "wall_timeout_s": 120,
    "final_map_grace_s": 3,
}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def count_scans(bag: Path) -> int:
    from slam_bench.datasets.open import open_sequence

    return sum(1 for _ in open_sequence(bag).scans())


def tum_rows(path: Path) -> list[list[float]]:
    rows = []
    for line in path.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            rows.append([float(v) for v in line.split()])
    return rows


@pytest.mark.e2e
def test_two_concurrent_runs_do_not_hear_each_other(tmp_path: Path) -> None:
    """Two sequences of different lengths, same topic names, run side by side: each run's
    trajectory has exactly its own sequence's scans, with its own stamps."""
    doc = {
        "iterations": 1,
        "jobs": 2,
        "limits": SHORT_LIMITS,
        "sequences": [
            {"name": "short", "synthetic": {"length": 6, "seed": 3}},
            {"name": "long", "synthetic": {"length": 10, "seed": 4, "start_stamp": 1400000000.0}},
        ],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    out = tmp_path / "out"
    text = io.StringIO()
    code = orchestrate(load_config(write_config(tmp_path, doc)), out, out=text, report=False)
    assert code == 0, text.getvalue()
    results = json.loads((out / layout.RESULTS_JSON).read_text())
    assert [r["status"] for r in results["runs"]] == ["ok", "ok"], text.getvalue()

    index = sqlite3.connect(out / layout.RUN_INDEX_DB)
    rows = index.execute(
        "SELECT sequence, domain_id, started_at, finished_at FROM runs ORDER BY sequence"
    ).fetchall()
    assert {r[1] for r in rows} == {DOMAIN_BASE, DOMAIN_BASE + 1}  # distinct domains
    (_, _, s1, f1), (_, _, s2, f2) = rows
    assert max(s1, s2) < min(f1, f2)  # they really overlapped in time

    for name, t0 in (("short", 1304000000.0), ("long", 1400000000.0)):
        bag = next(
            out / s["path"]
            for s in results["sequences"][name]["sources"]
            if s["path"].endswith(".bag")
        )
        traj = tum_rows(out / name / "odom" / "run-1" / layout.TRAJECTORY)
        assert len(traj) == count_scans(bag)
        stamps = [r[0] for r in traj]
        assert t0 <= min(stamps) and max(stamps) < t0 + 1000  # nothing from the other run

    assert results["sequences"]["long"]["has_reference"] is True
    assert results["sequences"]["long"]["floorplan"].startswith("sequences/long/")
    assert len(results["sequences"]["long"]["sources"]) >= 3
    assert results["runs"][0]["dir"] == "short/odom/run-1"
    assert results["machine"]["cpu_count"] >= 1 and results["machine"]["memory_bytes"] > 0
    assert results["software"]["rclpy"] and results["software"]["slam_bench"]
    assert results["config"]["jobs"] == 2 and len(results["config_hash"]) == 64
    res = results["runs"][0]["resources"]
    assert res["cpu_seconds"] > 0 and res["peak_rss_bytes"] > 10_000_000
    assert isinstance(results["runs"][0]["metrics"].get("ate_rmse"), float)
    summary = text.getvalue()
    assert "Summary: 2 runs, 2 ok" in summary and "short" in summary


@pytest.mark.e2e
def test_missing_executable_fails_before_anything_runs(tmp_path: Path) -> None:
    doc = {
        "sequences": [{"name": "s", "synthetic": {"length": 6}}],
        "algorithms": [{"name": "ghost", "command": ["ghost_slam_that_is_not_installed"]}],
    }
    cfg = write_config(tmp_path, doc)
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench", "orchestrate", str(cfg), "--output", str(out)],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "executable 'ghost_slam_that_is_not_installed' not found on PATH" in lines[0]
    assert "algorithms[0] (ghost).command" in lines[0]
    assert not out.exists()


@pytest.mark.e2e
def test_cli_typo_is_one_line(tmp_path: Path) -> None:
    doc = {
        "iteratons": 2,
        "sequences": [{"name": "s", "synthetic": {"length": 6}}],
        "algorithms": ["odom_slam"],
    }
    cfg = write_config(tmp_path, doc)
    proc = subprocess.run(
        [sys.executable, "-m", "slam_bench", "orchestrate", str(cfg)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        f"slam-bench orchestrate: error: {cfg}: unknown key"
        " 'iteratons' in top level (did you mean 'iterations'?)"
    )


def test_unwritable_output_is_a_clear_error(tmp_path: Path) -> None:
    doc = {
        "sequences": [{"name": "s", "synthetic": {"length": 6}}],
        "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
    }
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    with pytest.raises(ConfigError, match="folder is not writable"):
        orchestrate(load_config(write_config(tmp_path, doc)), blocker / "out", out=io.StringIO())
