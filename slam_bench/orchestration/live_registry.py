"""Which benchmarks run on this machine, and which ROS domains their runs use right now, so
that `slam-bench monitor` can find them without being told a domain id.

Each orchestrator keeps one file, REGISTRY_DIR/<pid>.json (protocol.LiveEntry; its runs
protocol.LiveRunEntry), rewritten atomically whenever a run starts or ends and removed when
the orchestrator ends.
A file whose process is gone (an orchestrator killed with SIGKILL) is ignored by readers and
removed by the next orchestrator that registers. REGISTRY_DIR is under the system temp dir
(tempfile.gettempdir(): TMPDIR moves it, which is how tests keep to themselves); it is
world-writable with the sticky bit, like /tmp, so benchmarks of several users share it.
The registry is advice for the monitor, never a lock: a write that fails is ignored.
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

from slam_bench.protocol import LiveEntry, LiveRunEntry
from slam_bench.results import atomic

REGISTRY_NAME = "slam_bench-live"


def registry_dir() -> Path:
    return Path(tempfile.gettempdir()) / REGISTRY_NAME


@dataclass(frozen=True)
class LiveRun:
    pid: int  # the orchestrator's
    output: str  # its results folder
    domain: int  # ROS_DOMAIN_ID of the run
    run: str  # "sequence/algorithm/run-k"


def _create_time(pid: int) -> float | None:
    try:
        return psutil.Process(pid).create_time()
    except psutil.Error:
        return None


def _live_pid(doc: dict[str, object]) -> int | None:
    """The file's orchestrator's pid if it still runs (same pid AND start time: pids get
    reused), else None."""
    pid, created = doc.get("pid"), doc.get("create_time")
    if not isinstance(pid, int) or not isinstance(created, (int, float)):
        return None
    now = _create_time(pid)
    return pid if now is not None and abs(now - created) < 1.0 else None


def _read(path: Path) -> dict[str, object] | None:
    """A registry file as JSON, unchecked (any user may have written it): readers check each
    field they take."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def live_runs(folder: Path | None = None) -> tuple[list[LiveRun], int]:
    """(runs in flight of every live benchmark, number of live benchmarks), stable order."""
    folder = folder or registry_dir()
    runs: list[LiveRun] = []
    benchmarks = 0
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        doc = _read(path)
        pid = None if doc is None else _live_pid(doc)
        if doc is None or pid is None:
            continue
        benchmarks += 1
        entries = doc.get("runs")
        for r in entries if isinstance(entries, list) else []:
            if isinstance(r, dict) and isinstance(r.get("domain"), int):
                runs.append(LiveRun(pid, str(doc.get("output")), r["domain"], str(r.get("run"))))
    return runs, benchmarks


class LiveRegistry:
    """This orchestrator's entry; thread-safe (executors call back from their threads)."""

    def __init__(self, output: Path, folder: Path | None = None) -> None:
        self.folder = folder or registry_dir()
        self.path = self.folder / f"{os.getpid()}.json"
        self._lock = threading.Lock()
        self._runs: dict[int, LiveRunEntry] = {}
        self._doc: LiveEntry = {
            "pid": os.getpid(),
            "create_time": _create_time(os.getpid()),
            "output": str(output),
            "started": time.time(),
            "runs": [],
        }
        try:
            self.folder.mkdir(exist_ok=True)
            if self.folder.stat().st_uid == os.getuid():
                os.chmod(self.folder, 0o1777)  # any user's benchmark may register
        except OSError:
            pass
        self._remove_dead()
        self._write()

    def run_started(self, run: str, domain: int) -> None:
        with self._lock:
            self._runs[domain] = {"domain": domain, "run": run, "since": time.time()}
        self._write()

    def run_finished(self, domain: int) -> None:
        with self._lock:
            self._runs.pop(domain, None)
        self._write()

    def close(self) -> None:
        with self._lock:
            self._runs.clear()
        try:
            self.path.unlink(missing_ok=True)
        except OSError:
            pass

    def _write(self) -> None:
        with self._lock:
            doc: LiveEntry = {
                **self._doc,
                "runs": sorted(self._runs.values(), key=lambda r: r["domain"]),
            }
            try:
                atomic.write_json(self.path, doc)
            except OSError:
                pass  # advice for the monitor only: never fail a benchmark over it

    def _remove_dead(self) -> None:
        for path in self.folder.glob("*.json") if self.folder.is_dir() else []:
            doc = _read(path)
            if path != self.path and (doc is None or _live_pid(doc) is None):
                try:
                    path.unlink()
                except OSError:
                    pass

    def __enter__(self) -> LiveRegistry:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
