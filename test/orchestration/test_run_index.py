"""The run index (runs.sqlite): which earlier runs --resume may reuse, and a corrupt index."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from slam_bench.orchestration.run_index import RunIndex
from slam_bench.orchestration.run_spec import RunResult
from slam_bench.results import layout


def test_run_index_resume_rules(tmp_path: Path) -> None:
    index = RunIndex(tmp_path / layout.RUN_INDEX_DB)
    run_dir = tmp_path / "s" / "a" / "run-1"
    run_dir.mkdir(parents=True)
    (run_dir / layout.RUN_JSON).write_text("{}")
    inputs = {"/x/seq.bag": "c" * 64}
    ok = RunResult(
        "s",
        "a",
        1,
        layout.STATUS_OK,
        None,
        str(run_dir),
        metrics={"ate_rmse": 0.12},
        resources={"cpu_seconds": 1.5},
        wall_time_s=3.0,
    )
    index.record(ok, "h1", inputs, started_at=time.time(), domain_id=52)
    got = index.reusable("s", "a", 1, "h1")
    assert got is not None and got.metrics == {"ate_rmse": 0.12} and got.wall_time_s == 3.0
    assert index.reusable("s", "a", 1, "h2") is None  # config changed
    assert index.reusable("s", "a", 2, "h1") is None  # never ran
    bad = RunResult("s", "a", 1, layout.STATUS_FAILED, "SLAM exited with code 3", str(run_dir))
    index.record(bad, "h1", inputs)
    assert index.reusable("s", "a", 1, "h1") is None  # failed runs are rerun
    index.record(ok, "h1", inputs)
    (run_dir / layout.RUN_JSON).unlink()
    assert index.reusable("s", "a", 1, "h1") is None  # folder gone: rerun
    index.close()
    again = RunIndex(tmp_path / layout.RUN_INDEX_DB)  # persisted, in WAL mode
    assert [r["status"] for r in again.all()] == ["ok"]
    assert again._db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    again.close()


def test_corrupt_index_is_input_error(tmp_path: Path) -> None:
    path = tmp_path / layout.RUN_INDEX_DB
    path.write_bytes(b"garbage" * 100)
    from slam_bench.errors import InputError

    with pytest.raises(InputError, match="not a usable run index"):
        RunIndex(path)
