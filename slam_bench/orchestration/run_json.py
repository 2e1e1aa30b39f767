"""run.json, the record of one run, written by one function so every run folder has the same
keys whether the run ran (run.py) or never started (orchestrate.py: its sequence could not be
read). Keys a run that never started cannot have are null or empty, not absent
(docs/results-layout.md)."""

from __future__ import annotations

import datetime
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from slam_bench.orchestration.processes import ManagedProcess
from slam_bench.orchestration.run_spec import RunSpec
from slam_bench.protocol import PlayerStats, RecorderState
from slam_bench.results import layout
from slam_bench.results.atomic import write_json


def write_run_json(
    run_dir: Path,
    spec: RunSpec,
    status: str,
    reason: str | None,
    *,
    started_unix: float | None = None,
    wall_time_s: float = 0.0,
    timings: dict[str, Any] | None = None,
    processes: Mapping[str, ManagedProcess] | None = None,
    player: PlayerStats | None = None,
    recorder: RecorderState | None = None,
    shm_files_removed: int = 0,
    escaped_processes_killed: int = 0,
) -> None:
    procs = processes or {}
    started = (
        None
        if started_unix is None
        else datetime.datetime.fromtimestamp(started_unix, datetime.timezone.utc).isoformat()
    )
    write_json(
        Path(run_dir) / layout.RUN_JSON,
        {
            "status": status,
            "reason": reason,
            "sequence": spec.sequence.name,
            "algorithm": spec.algorithm.name,
            "iteration": spec.iteration,
            "domain_id": spec.domain_id,
            "started": started,
            "wall_time_s": wall_time_s,
            "timings": timings or {},
            "exit_codes": {n: p.returncode for n, p in procs.items()},
            "commands": {n: p.argv for n, p in procs.items()},
            "processes": {n: p.describe() for n, p in procs.items()},
            "player": player,
            "recorder": recorder,
            "shm_files_removed": shm_files_removed,
            "escaped_processes_killed": escaped_processes_killed,
            "spec": spec.to_dict(),
        },
    )
