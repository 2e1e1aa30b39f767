"""Small results folders with chosen numbers, for the unit tests of slam_bench.compare: just
results.json and the run folders (run.json, metrics.json, resources.json), written to the
layout; maps and real runs are in report_fixture.py and test_compare_e2e.py."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from slam_bench.results import layout


def write_folder(root: Path, cells: dict[tuple[str, str], list[dict[str, Any] | None]]) -> Path:
    """cells: (sequence, algorithm) -> one entry per iteration: {"metrics": {...},
    "resources": {...}} for an ok run, None for a failed one."""
    runs = []
    for (seq, alg), iterations in cells.items():
        for it, values in enumerate(iterations, start=1):
            d = layout.run_dir(root, seq, alg, it)
            d.mkdir(parents=True, exist_ok=True)
            ok = values is not None
            metrics = dict((values or {}).get("metrics", {}))
            resources = dict((values or {}).get("resources", {}))
            status = layout.STATUS_OK if ok else layout.STATUS_FAILED
            (d / layout.METRICS_JSON).write_text(json.dumps(metrics))
            (d / layout.RESOURCES_JSON).write_text(json.dumps(resources))
            (d / layout.RUN_JSON).write_text(json.dumps({"status": status}))
            runs.append(
                {
                    "sequence": seq,
                    "algorithm": alg,
                    "iteration": it,
                    "status": status,
                    "reason": None if ok else "the SLAM exited with code 1 during the run",
                    "dir": str(d.relative_to(root)),
                    "metrics": metrics,
                    "resources": resources,
                    "wall_time_s": 1.0,
                }
            )
    sequences = {seq: {"sources": [], "has_reference": True} for seq, _ in cells}
    (root / layout.RESULTS_JSON).write_text(
        json.dumps(
            {
                "schema": 1,
                "created": "2026-12-15T19:00:00+00:00",
                "config": {},
                "config_hash": "x",
                "sequences": sequences,
                "runs": runs,
            }
        )
    )
    return root


def ok(ate: float, cpu: float = 1.0, **more: Any) -> dict[str, Any]:
    """An ok run with an ATE RMSE and a CPU time (and any more metrics.json keys)."""
    return {
        "metrics": {"ate_rmse": ate, "corners": 10, **more},
        "resources": {
            "cpu_seconds": cpu,
            "per_scan_latency_ms": {"median": 2.0, "n": 5},
            "cpu_percent": [[0.0, 50.0]],
            "rate": 0.0,
        },
    }
