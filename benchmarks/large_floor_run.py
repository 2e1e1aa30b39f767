"""One benchmark run of odom_slam on the large synthetic floor, shared by bench_storage.py and
bench_memory.py (not a benchmark itself).

The sequence (`synthetic: {floor: large, length: 2100}`, seed 1: 118,171 scans, 2,954 s,
2.1 km) is generated once into --sequence-dir (reused when up to date, ~35 s of CPU) and
played whole or for its first `duration` seconds, at rate 0 (as fast as the SLAM keeps up),
with the default map period (2 s) and the default map budget unless told otherwise.
"""

from __future__ import annotations

import io
import json
import os
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from slam_bench.datasets.synthetic import SyntheticOptions, generate  # noqa: E402
from slam_bench.orchestration.config import parse_config  # noqa: E402
from slam_bench.orchestration.orchestrate import orchestrate  # noqa: E402
from slam_bench.results import layout  # noqa: E402

LENGTH_M = 2100.0
SEQUENCE = "large-floor"
ALGORITHM = "odom_slam"


# Odometry without error: odom_slam's map is then the floor's, not widened by drift.
EXACT_ODOMETRY = {
    "odom_scale_error": 0.0,
    "odom_yaw_bias_deg_per_min": 0.0,
    "odom_trans_noise": 0.0,
    "odom_rot_noise": 0.0,
}


def prepare(sequence_dir: Path, exact_odometry: bool = False) -> Any:
    """The large floor's bag, ground truth and floor plan (cached by options)."""
    extra: dict[str, Any] = EXACT_ODOMETRY if exact_odometry else {}
    return generate(sequence_dir, SyntheticOptions(floor="large", length=LENGTH_M, seed=1, **extra))


def run(
    out: Path,
    sequence_dir: Path,
    duration: float | None = None,
    budget_mb: float | None = None,
    exact_odometry: bool = False,
) -> Path:
    """The run folder of one odom_slam run on the large floor (an existing ok run is reused)."""
    run_dir = layout.run_dir(out, SEQUENCE, ALGORITHM, 1)
    if _ok(run_dir, duration):
        return run_dir
    seq = prepare(sequence_dir, exact_odometry)
    entry: dict[str, Any] = {
        "name": SEQUENCE,
        "path": str(seq.bag),
        "preset": "mit_stata",
        "reference": str(seq.ground_truth_tum),
        "floorplan": str(seq.floorplan_yaml),
    }
    if duration is not None:
        entry["duration"] = duration
    doc: dict[str, Any] = {
        "iterations": 1,
        "jobs": 1,
        "rate": 0,
        "limits": {
            "startup_timeout_s": 60,
            "stall_timeout_sim_s": 60,
            "wall_timeout_s": 4 * 3600,
            "final_map_grace_s": 60,
        },
        "sequences": [entry],
        "algorithms": [{"name": ALGORITHM, "builtin": ALGORITHM}],
    }
    if budget_mb is not None:
        doc["storage"] = {"map_budget_mb": budget_mb}
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    log = io.StringIO()
    code = orchestrate(
        parse_config(doc, base_dir=out, label="large_floor_run"), out, out=log, report=False
    )
    if code != 0 or not _ok(run_dir, duration):
        raise SystemExit(f"the large-floor run failed (exit {code}):\n{log.getvalue()}")
    return run_dir


def _ok(run_dir: Path, duration: float | None) -> bool:
    """A finished ok run of the same span (a folder from another duration is not reused)."""
    try:
        rj = json.loads((run_dir / layout.RUN_JSON).read_text())
        return rj["status"] == layout.STATUS_OK and rj["spec"]["duration_s"] == duration
    except (OSError, ValueError, KeyError, TypeError):
        return False
