"""DIR/runs.sqlite: one row per run (sequence, algorithm, iteration), written as each run ends.

It is what `--resume` trusts: a run is reused only if it finished ok with the same config hash
and the same input digests, and its run folder still holds run.json. WAL mode keeps readers
(a report built while the benchmark runs) from blocking the writer; every write is its own
transaction, so a killed orchestrator loses at most the run that was being written.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

from slam_bench.errors import InputError
from slam_bench.orchestration.run_spec import RunResult
from slam_bench.results import layout

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    sequence      TEXT NOT NULL,
    algorithm     TEXT NOT NULL,
    iteration     INTEGER NOT NULL,
    config_hash   TEXT NOT NULL,
    input_sha256  TEXT NOT NULL,
    status        TEXT NOT NULL,
    reason        TEXT,
    dir           TEXT NOT NULL,
    metrics       TEXT NOT NULL,
    resources     TEXT NOT NULL,
    exit_codes    TEXT NOT NULL,
    wall_time_s   REAL,
    started_at    REAL,
    finished_at   REAL,
    domain_id     INTEGER,
    PRIMARY KEY (sequence, algorithm, iteration)
)
"""


class RunIndex:
    """Thread-safe: executors report results from their own threads.

    Run folders are stored relative to the results folder (`root`, by default the folder
    holding the index), so a copied or moved results folder resumes from its own runs: an
    absolute path would point a copy at the original's folders and mix their metrics and maps.
    """

    def __init__(self, path: Path, root: Path | None = None) -> None:
        self.path = Path(path)
        self.root = Path(root if root is not None else self.path.parent).resolve()
        self._lock = threading.Lock()
        try:
            self._db = sqlite3.connect(
                str(self.path), timeout=30.0, check_same_thread=False, isolation_level=None
            )
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.execute(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a usable run index ({exc})") from None

    def close(self) -> None:
        with self._lock:
            self._db.close()

    def record(
        self,
        result: RunResult,
        config_hash: str,
        input_sha256: dict[str, str],
        started_at: float | None = None,
        domain_id: int | None = None,
    ) -> None:
        """Insert or replace the row of this run (a rerun overwrites the old outcome)."""
        row = (
            result.sequence,
            result.algorithm,
            result.iteration,
            config_hash,
            json.dumps({self._relative(k): v for k, v in input_sha256.items()}, sort_keys=True),
            result.status,
            result.reason,
            self._relative(result.dir),
            _dumps(result.metrics),
            _dumps(result.resources),
            _dumps(result.exit_codes),
            result.wall_time_s,
            started_at,
            time.time(),
            domain_id,
        )
        with self._lock, self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO runs (sequence, algorithm, iteration, config_hash,"
                " input_sha256, status, reason, dir, metrics, resources, exit_codes,"
                " wall_time_s, started_at, finished_at, domain_id)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                row,
            )

    def get(self, sequence: str, algorithm: str, iteration: int) -> dict[str, Any] | None:
        with self._lock:
            cur = self._db.execute(
                "SELECT * FROM runs WHERE sequence=? AND algorithm=? AND iteration=?",
                (sequence, algorithm, iteration),
            )
            row = cur.fetchone()
            names = [d[0] for d in cur.description]
        if row is None:
            return None
        rec = dict(zip(names, row))
        for key in ("input_sha256", "metrics", "resources", "exit_codes"):
            rec[key] = json.loads(rec[key]) if rec[key] else {}
        return rec

    def all(self) -> list[dict[str, Any]]:
        with self._lock:
            keys = self._db.execute(
                "SELECT sequence, algorithm, iteration FROM runs"
                " ORDER BY sequence, algorithm, iteration"
            ).fetchall()
        return [r for k in keys if (r := self.get(*k)) is not None]

    def reusable(
        self, sequence: str, algorithm: str, iteration: int, config_hash: str
    ) -> RunResult | None:
        """The stored result if the run finished ok with the same config hash, which covers
        the input digests too (matrix.run_hash), and its folder is still there."""
        rec = self.get(sequence, algorithm, iteration)
        if rec is None or rec["status"] != layout.STATUS_OK:
            return None
        if rec["config_hash"] != config_hash:
            return None
        run_dir = self.resolve(rec["dir"])
        if run_dir is None or not (run_dir / layout.RUN_JSON).is_file():
            return None
        return RunResult(
            sequence=sequence,
            algorithm=algorithm,
            iteration=iteration,
            status=rec["status"],
            reason=rec["reason"],
            dir=str(run_dir),
            metrics=rec["metrics"],
            resources=rec["resources"],
            wall_time_s=rec["wall_time_s"] or 0.0,
            exit_codes=rec["exit_codes"],
        )

    def _relative(self, path: str) -> str:
        """Relative to the results folder where inside it (every run folder, the prepared
        synthetic inputs); other inputs keep their absolute paths."""
        try:
            return Path(path).resolve().relative_to(self.root).as_posix()
        except ValueError:
            return str(path)

    def resolve(self, stored: str) -> Path | None:
        """The run folder a stored `dir` names inside this results folder; None for an
        absolute path elsewhere (an index written before paths were relative, then copied:
        its runs are not this folder's)."""
        p = Path(stored)
        if not p.is_absolute():
            return self.root / p
        try:
            p.resolve().relative_to(self.root)
        except ValueError:
            return None
        return p


def _dumps(obj: Any) -> str:
    from slam_bench.results.atomic import _jsonable

    return json.dumps(obj, sort_keys=True, default=_jsonable)
