"""What a job's live page shows, from outputs that exist without the service.

- Which runs are in flight: the orchestrator's live registry (orchestration/live_registry.py).
  Each job's orchestrate runs with its own TMPDIR, so the registry folder under it lists that
  job's runs only (ROS domain leases stay machine-wide: they live in /tmp itself).
- Live topic metrics (scans processed, ATE so far, occupied proportion, map update rate, sim
  time; the player's state and scans sent): `slam-bench monitor --json` itself, run as a child
  of the job with the same TMPDIR, so it joins exactly that job's runs. The service never
  imports rclpy; it reads the monitor's log lines (one JSON object per run per update,
  protocol.MonitorRecord).
- Finished runs: results.json, which the orchestrator rewrites after every run.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any, cast

from slam_bench.orchestration.live_registry import REGISTRY_NAME, live_runs
from slam_bench.protocol import MonitorRecord
from slam_bench.results import layout

__all__ = ["MonitorLog", "NOT_RUN", "never_ran", "parse_monitor_line", "snapshot"]

NOT_RUN = "not_run"  # a run of a job that ended before it (cancelled runs say "cancelled")


def parse_monitor_line(line: str) -> MonitorRecord | None:
    """One `slam-bench monitor --json` line; None for other lines (the monitor's messages go to
    stderr, but a half-written or foreign line must not stop the page)."""
    try:
        rec = json.loads(line)
    except ValueError:
        return None
    if not isinstance(rec, dict) or not isinstance(rec.get("run"), str):
        return None
    return cast(MonitorRecord, rec)


class MonitorLog:
    """The latest parsed line per run, read incrementally from the monitor's stdout log."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._offset = 0
        self._partial = b""
        self._lock = threading.Lock()
        self.latest: dict[str, MonitorRecord] = {}

    def read(self) -> dict[str, MonitorRecord]:
        with self._lock:
            try:
                with open(self.path, "rb") as fh:
                    fh.seek(self._offset)
                    chunk = fh.read(1 << 20)
            except OSError:
                return dict(self.latest)
            self._offset += len(chunk)
            data = self._partial + chunk
            lines = data.split(b"\n")
            self._partial = lines.pop()
            for raw in lines:
                rec = parse_monitor_line(raw.decode("utf-8", "replace"))
                if rec is not None:
                    self.latest[rec["run"]] = rec
            return dict(self.latest)


def _results(results_dir: Path) -> dict[str, dict[str, Any]]:
    try:
        doc = json.loads((results_dir / layout.RESULTS_JSON).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    out = {}
    for r in doc.get("runs") or []:
        if isinstance(r, dict):
            out[f"{r.get('sequence')}/{r.get('algorithm')}/run-{r.get('iteration')}"] = r
    return out


def never_ran(runs: list[str], results_dir: Path) -> list[str]:
    """The runs with no result once their job has ended: they never ran (or never finished)."""
    finished = _results(results_dir)
    return [label for label in runs if label not in finished]


def snapshot(
    job: dict[str, Any],
    runs: list[str],
    results_dir: Path,
    tmp_dir: Path,
    monitor: MonitorLog | None,
    running: bool,
    scans: dict[str, int] | None = None,
) -> dict[str, Any]:
    """The job and each of its runs: pending, running (with live metrics and, where the
    sequence's scan count is known, `progress` 0..1 of scans sent) or finished; once the job
    has ended, a run without a result is `cancelled` (the job was) or `not_run`."""
    finished = _results(results_dir)
    in_flight: dict[str, int] = {}
    if running:
        flying, _ = live_runs(tmp_dir / REGISTRY_NAME)
        in_flight = {r.run: r.domain for r in flying}
    live = monitor.read() if monitor is not None else {}
    ended = None if running else ("cancelled" if job.get("state") == "cancelled" else NOT_RUN)
    rows = []
    for label in runs:
        row: dict[str, Any] = {"run": label, "state": "pending"}
        rec = finished.get(label)
        if rec is not None:
            metrics = rec.get("metrics") or {}
            row.update(
                state=rec.get("status"),
                reason=rec.get("reason"),
                reused=bool(rec.get("reused")),
                wall_time_s=rec.get("wall_time_s"),
                ate_rmse=metrics.get("ate_rmse"),
                occupied_proportion=metrics.get("occupied_proportion"),
            )
            processed = (rec.get("resources") or {}).get("scans_processed")
            if processed is not None:
                row["scans_processed"] = processed
        elif label in in_flight:
            row.update(state="running", domain=in_flight[label])
            row.update({k: v for k, v in live.get(label, {}).items() if k not in ("run", "domain")})
            total = (scans or {}).get(label.split("/")[0])
            if total and isinstance(row.get("scans_sent"), int):
                row["progress"] = round(min(1.0, row["scans_sent"] / total), 3)
        elif ended is not None:
            row["state"] = ended
        rows.append(row)
    done = sum(r["run"] in finished for r in rows)
    return {
        "job": job,
        "runs": rows,
        "finished_runs": done,
        "not_run": sum(r["state"] in ("cancelled", NOT_RUN) for r in rows),
        "total_runs": len(rows),
    }
