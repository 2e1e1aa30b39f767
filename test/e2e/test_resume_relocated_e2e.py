"""--resume in a copied or moved results folder: runs.sqlite and results.json held absolute
paths, so a copy resumed from the original's run folders (mixing metrics and maps of different
runs) and a moved folder reran everything. Paths are relative to the results folder now."""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from orchestrate_helpers import pin_domains, write_config

from slam_bench.results import layout

pytestmark = pytest.mark.e2e

REPO = Path(__file__).resolve().parents[2]
DOMAIN_BASE = 95  # this file's ROS_DOMAIN_IDs: 95..96
LIMITS = {
    "startup_timeout_s": 90,
    "stall_timeout_sim_s": 20,
    "wall_timeout_s": 300,
    "final_map_grace_s": 3,
}


@pytest.fixture(autouse=True)
def _domains(monkeypatch: pytest.MonkeyPatch) -> None:
    pin_domains(monkeypatch, DOMAIN_BASE)


def _orchestrate(cfg: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "slam_bench",
            "orchestrate",
            str(cfg),
            "--output",
            str(out),
            "--no-report",
            *extra,
        ],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        cwd=REPO,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done


def _stored_dirs(out: Path) -> list[str]:
    with sqlite3.connect(out / layout.RUN_INDEX_DB) as db:
        return [r[0] for r in db.execute("SELECT dir FROM runs ORDER BY iteration")]


def _check_self_contained(out: Path, elsewhere: Path) -> None:
    """Every path either file names is relative, and nothing points at the other folder."""
    assert _stored_dirs(out) == ["synth/odom/run-1", "synth/odom/run-2"]
    results = json.loads((out / layout.RESULTS_JSON).read_text())
    assert [r["dir"] for r in results["runs"]] == ["synth/odom/run-1", "synth/odom/run-2"]
    assert str(elsewhere) not in json.dumps(results)
    with sqlite3.connect(out / layout.RUN_INDEX_DB) as db:
        assert str(elsewhere) not in json.dumps(db.execute("SELECT * FROM runs").fetchall())


def test_resume_in_a_copy_and_in_a_moved_folder(tmp_path: Path) -> None:
    cfg = write_config(
        tmp_path,
        {
            "iterations": 2,
            "jobs": 2,
            "limits": LIMITS,
            "sequences": [{"name": "synth", "synthetic": {"length": 6, "seed": 5}}],
            "algorithms": [{"name": "odom", "builtin": "odom_slam"}],
        },
    )
    original = tmp_path / "original"
    _orchestrate(cfg, original)
    assert _stored_dirs(original) == ["synth/odom/run-1", "synth/odom/run-2"]

    # A copy whose run 2 is unfinished must rerun run 2 in the copy, not reuse the original's.
    copy = tmp_path / "copy"
    shutil.copytree(original, copy)
    (copy / "synth" / "odom" / "run-2" / layout.RUN_JSON).unlink()
    resumed = _orchestrate(cfg, copy, "--resume")
    assert "synth/odom/run-1" in resumed.stdout and "reused (--resume)" in resumed.stdout
    assert resumed.stdout.count("[start]") == 1 and "[start] synth/odom/run-2" in resumed.stdout
    runs = json.loads((copy / layout.RESULTS_JSON).read_text())["runs"]
    assert [(r["iteration"], r["status"], r["reused"]) for r in runs] == [
        (1, "ok", True),
        (2, "ok", False),
    ]
    assert (copy / "synth" / "odom" / "run-2" / layout.RUN_JSON).is_file()
    _check_self_contained(copy, original)

    # A moved folder resumes from its own runs: nothing is rerun.
    moved = tmp_path / "moved"
    original.rename(moved)
    resumed = _orchestrate(cfg, moved, "--resume")
    assert "[start]" not in resumed.stdout, resumed.stdout
    runs = json.loads((moved / layout.RESULTS_JSON).read_text())["runs"]
    assert [(r["status"], r["reused"]) for r in runs] == [("ok", True), ("ok", True)]
    _check_self_contained(moved, original)
