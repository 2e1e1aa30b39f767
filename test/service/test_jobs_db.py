"""DIR/jobs.sqlite and the queue's state changes, without processes: a cancel and the start of
a job race on one conditional UPDATE each, so neither is lost."""

from __future__ import annotations

from pathlib import Path

from slam_bench.service.jobs_db import CANCELLED, CANCELLING, QUEUED, RUNNING, JobStore
from slam_bench.service.models import JobView
from slam_bench.service.runner import Runner


def test_jobs_survive_a_new_connection(tmp_path: Path) -> None:
    store = JobStore(tmp_path / "jobs.sqlite")
    job = store.add("alice", {"iterations": 1}, ["s/a/run-1"])
    store.close()
    again = JobStore(tmp_path / "jobs.sqlite")
    got = again.get(job.id)
    assert got is not None and (got.owner, got.state, got.runs) == ("alice", QUEUED, ["s/a/run-1"])
    assert got.config == {"iterations": 1}
    again.close()


def test_cancel_and_start_race_on_the_state(tmp_path: Path) -> None:
    store = JobStore(tmp_path / "jobs.sqlite")
    runner = Runner(store, tmp_path / "jobs", max_jobs=1)  # never started: no thread
    queued = store.add("alice", {}, [])
    cancelled = runner.cancel(queued.id)
    assert cancelled is not None and cancelled.state == CANCELLED
    assert not store.update_if(queued.id, QUEUED, state=RUNNING)  # a start comes too late

    running = store.add("alice", {}, [])
    assert store.update_if(running.id, QUEUED, state=RUNNING)  # the queue claimed it
    after = runner.cancel(running.id)
    assert after is not None and after.state == CANCELLING  # the queue thread signals it
    assert [j.id for j in store.in_state(QUEUED)] == []
    store.close()


def test_a_database_from_before_not_run_gains_the_column(tmp_path: Path) -> None:
    """jobs.sqlite of an earlier release (no not_run column): opened, migrated, still read; a
    job cancelled before it started records every run as not run, results kept or not."""
    import sqlite3

    from slam_bench.service import jobs_db

    old_schema = jobs_db._SCHEMA.replace(",\n    not_run       TEXT NOT NULL DEFAULT '[]'", "")
    assert "not_run" not in old_schema
    with sqlite3.connect(tmp_path / "jobs.sqlite") as db:
        db.execute(old_schema)
        db.execute(
            "INSERT INTO jobs (owner, created, state, config, runs) VALUES"
            " ('alice', 1.0, 'queued', '{}', '[\"s/a/run-1\", \"s/a/run-2\"]')"
        )
    store = JobStore(tmp_path / "jobs.sqlite")
    old = store.get(1)
    assert old is not None and old.not_run == [] and JobView.of(old).not_run == 0
    cancelled = Runner(store, tmp_path / "jobs", max_jobs=1).cancel(1)
    assert cancelled is not None and cancelled.not_run == ["s/a/run-1", "s/a/run-2"]
    store.close()
