"""DIR/jobs.sqlite and the queue's state changes, without processes: a cancel and the start of
a job race on one conditional UPDATE each, so neither is lost."""

from __future__ import annotations

from pathlib import Path

from slam_bench.service.jobs_db import CANCELLED, CANCELLING, QUEUED, RUNNING, JobStore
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
