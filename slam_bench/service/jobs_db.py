"""DIR/jobs.sqlite: every job the service accepted, as the run index keeps runs.

One row per job, written in its own transaction at each change of state, WAL mode so readers
never block the queue. It is what survives a server killed with SIGKILL: on start the service
reads back the jobs that were running and resumes them (see runner.py).
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "QUEUED",
    "RUNNING",
    "CANCELLING",
    "DONE",
    "FAILED",
    "CANCELLED",
    "FINAL",
    "Job",
    "JobStore",
]

QUEUED, RUNNING, CANCELLING = "queued", "running", "cancelling"
DONE, FAILED, CANCELLED = "done", "failed", "cancelled"
FINAL = (DONE, FAILED, CANCELLED)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id            INTEGER PRIMARY KEY AUTOINCREMENT,
    owner         TEXT NOT NULL,
    created       REAL NOT NULL,
    state         TEXT NOT NULL,
    config        TEXT NOT NULL,
    runs          TEXT NOT NULL,
    resume        INTEGER NOT NULL DEFAULT 0,
    pid           INTEGER,
    pid_created   REAL,
    started       REAL,
    finished      REAL,
    exit_code     INTEGER,
    message       TEXT,
    attempts      INTEGER NOT NULL DEFAULT 0,
    not_run       TEXT NOT NULL DEFAULT '[]'
)
"""
# Columns added after the first release, for a jobs.sqlite made before them.
_ADDED = {"not_run": "TEXT NOT NULL DEFAULT '[]'"}


@dataclass(frozen=True)
class Job:
    id: int
    owner: str
    created: float
    state: str
    config: dict[str, Any]
    runs: list[str]  # "sequence/algorithm/run-k" of every run of the matrix
    resume: bool
    pid: int | None
    pid_created: float | None
    started: float | None
    finished: float | None
    exit_code: int | None
    message: str | None
    attempts: int
    # runs that never ran (the job was cancelled, or its orchestrator stopped, before them),
    # set when the job ends
    not_run: list[str]


class JobStore:
    def __init__(self, path: Path) -> None:
        self._lock = threading.Lock()
        self._db = sqlite3.connect(
            str(path), timeout=30.0, check_same_thread=False, isolation_level=None
        )
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute(_SCHEMA)
        have = {row[1] for row in self._db.execute("PRAGMA table_info(jobs)")}
        for name, decl in _ADDED.items():
            if name not in have:
                self._db.execute(f"ALTER TABLE jobs ADD COLUMN {name} {decl}")

    def close(self) -> None:
        with self._lock:
            self._db.close()

    def add(self, owner: str, config: dict[str, Any], runs: list[str]) -> Job:
        with self._lock, self._db:
            cur = self._db.execute(
                "INSERT INTO jobs (owner, created, state, config, runs) VALUES (?, ?, ?, ?, ?)",
                (owner, time.time(), QUEUED, json.dumps(config), json.dumps(runs)),
            )
            job_id = cur.lastrowid
        assert job_id is not None
        job = self.get(job_id)
        assert job is not None
        return job

    def get(self, job_id: int) -> Job | None:
        rows = self._select("WHERE id=?", (job_id,))
        return rows[0] if rows else None

    def all(self) -> list[Job]:
        return self._select("ORDER BY id DESC", ())

    def in_state(self, *states: str) -> list[Job]:
        marks = ",".join("?" * len(states))
        return self._select(f"WHERE state IN ({marks}) ORDER BY id", states)

    def update(self, job_id: int, **changes: Any) -> None:
        if not changes:
            return
        changes = _encoded(changes)
        cols = ", ".join(f"{k}=?" for k in changes)
        with self._lock, self._db:
            self._db.execute(f"UPDATE jobs SET {cols} WHERE id=?", (*changes.values(), job_id))

    def update_if(self, job_id: int, expected: str, /, **changes: Any) -> bool:
        """Change the row only if the job is still in state `expected` (the queue and a
        cancel race for a queued job)."""
        changes = _encoded(changes)
        cols = ", ".join(f"{k}=?" for k in changes)
        with self._lock, self._db:
            cur = self._db.execute(
                f"UPDATE jobs SET {cols} WHERE id=? AND state=?",
                (*changes.values(), job_id, expected),
            )
            return cur.rowcount == 1

    def _select(self, where: str, args: tuple[Any, ...]) -> list[Job]:
        with self._lock:
            cur = self._db.execute(f"SELECT * FROM jobs {where}", args)
            names = [d[0] for d in cur.description]
            rows = cur.fetchall()
        out = []
        for row in rows:
            rec = dict(zip(names, row))
            rec["config"] = json.loads(rec["config"])
            rec["runs"] = json.loads(rec["runs"])
            rec["not_run"] = json.loads(rec["not_run"])
            rec["resume"] = bool(rec["resume"])
            out.append(Job(**rec))
        return out


def _encoded(changes: dict[str, Any]) -> dict[str, Any]:
    """List columns (not_run) are stored as JSON."""
    return {k: json.dumps(v) if isinstance(v, list) else v for k, v in changes.items()}
