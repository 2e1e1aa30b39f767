"""The queue with real processes: a real `slam-bench serve`, jobs submitted with an API token.
With `max_jobs: 1` the second job waits; cancelling it ends it at once, cancelling the running
one signals its process group and leaves no process of the job behind (the orchestrator, its
runs, the job's monitor). ROS_DOMAIN_IDs from 88 (this file's)."""

from __future__ import annotations

import json
import os
import sqlite3
import time
from pathlib import Path

import psutil
import pytest
from service_server import ServiceProcess, add_token, service_folder

DOMAIN = 88
pytestmark = pytest.mark.e2e


def _state(server: ServiceProcess, job_id: int) -> dict:
    return server.get(f"/api/jobs/{job_id}")


def _wait(what, timeout_s: float, poll_s: float = 0.3):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = what()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(f"not within {timeout_s} s")


def _processes_naming(text: str) -> list[psutil.Process]:
    found = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any(text in part for part in p.info["cmdline"] or []):
                found.append(p)
        except psutil.Error:
            pass
    return found


def test_queue_and_cancel_by_process_group(tmp_path: Path) -> None:
    data = service_folder(tmp_path, DOMAIN, max_jobs=1)
    auth = {"Authorization": f"Bearer {add_token(data, 'carol')}"}
    server = ServiceProcess(data).start()
    try:
        job = {
            "iterations": 3,
            "jobs": 1,
            "sequences": [{"name": "office", "path": "library/office"}],
            "algorithms": ["odom_slam"],
        }
        first = server.post_json("/api/jobs", job, auth)["id"]
        second = server.post_json("/api/jobs", job, auth)["id"]
        _wait(lambda: any(r["state"] == "running" for r in _state(server, first)["runs"]), 180)
        assert _state(server, second)["job"]["state"] == "queued"  # max_jobs: 1

        assert server.post_json(f"/api/jobs/{second}/cancel", {}, auth)["state"] == "cancelled"
        with sqlite3.connect(data / "jobs.sqlite") as db:
            (pid,) = db.execute("SELECT pid FROM jobs WHERE id=?", (first,)).fetchone()
        results = data / "jobs" / str(first) / "results"
        assert os.getpgid(pid) == pid  # the orchestrator leads its own process group
        assert _processes_naming(str(results))  # its runs are up

        assert server.post_json(f"/api/jobs/{first}/cancel", {}, auth)["state"] == "cancelling"
        done = _wait(lambda: (s := _state(server, first)["job"])["state"] == "cancelled" and s, 90)
        assert "cancelled" in done["message"]
        with pytest.raises(ProcessLookupError):
            os.killpg(pid, 0)  # nothing left in the group
        job_dir = str(data / "jobs" / str(first))  # runs, the monitor: every one ends
        _wait(lambda: not _processes_naming(job_dir), 30)
        assert not (data / "jobs" / str(second) / "results").exists()  # never started
        listed = {j["id"]: j["state"] for j in server.get("/api/jobs")["jobs"]}
        assert listed == {first: "cancelled", second: "cancelled"}
        # Runs that never started end cancelled (API, page and job store), none stays pending.
        runs = {r["run"]: r["state"] for r in _state(server, first)["runs"]}
        never = [run for run, state in runs.items() if state == "cancelled"]
        assert "office/odom_slam/run-3" in never and "pending" not in runs.values(), runs
        assert [r["state"] for r in _state(server, second)["runs"]] == ["cancelled"] * 3
        with sqlite3.connect(data / "jobs.sqlite") as db:
            stored = dict(db.execute("SELECT id, not_run FROM jobs").fetchall())
        assert json.loads(stored[first]) == never
        assert len(json.loads(stored[second])) == 3
    finally:
        server.stop()
