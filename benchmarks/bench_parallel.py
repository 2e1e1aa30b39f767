"""How much do parallel runs buy? Wall time of N runs with --jobs 2 against --jobs 1.

    python benchmarks/bench_parallel.py [--runs 4] [--algorithm tiny_slam] [--length 20]

Prints both wall times, the speed-up, the parallel efficiency (speed-up / jobs) and the
per-run start-up overhead: from the run's start to the player's first scan (run.json
timings.playback_started_s), i.e. what every run pays before the SLAM sees data.
ROS_DOMAIN_IDs: SLAM_BENCH_DOMAIN_BASE (default 70) and the next one.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from slam_bench.orchestration.config import parse_config  # noqa: E402
from slam_bench.orchestration.orchestrate import orchestrate  # noqa: E402
from slam_bench.results import layout  # noqa: E402


def run_matrix(root: Path, jobs: int, args: argparse.Namespace) -> tuple[float, list[dict]]:
    doc = {
        "iterations": args.runs,
        "jobs": jobs,
        "rate": 0,
        "sequences": [{"name": "synth", "synthetic": {"length": args.length, "seed": 11}}],
        "algorithms": [{"name": args.algorithm, "builtin": args.algorithm}],
    }
    cfg = parse_config(doc, base_dir=root, label="bench_parallel")
    out = root / f"jobs-{jobs}"
    # The synthetic sequence is generated before the clock starts (it is shared by both).
    orchestrate_log = io.StringIO()
    t0 = time.monotonic()
    code = orchestrate(cfg, out, out=orchestrate_log, report=False)
    wall = time.monotonic() - t0
    if code != 0:
        raise SystemExit(f"jobs={jobs}: orchestrate returned {code}\n{orchestrate_log.getvalue()}")
    runs = json.loads((out / layout.RESULTS_JSON).read_text())["runs"]
    bad = [r for r in runs if r["status"] != layout.STATUS_OK]
    if bad:
        print(f"warning: jobs={jobs}: {len(bad)} runs not ok: {bad[0]['reason']}")
    details = [json.loads((out / r["dir"] / layout.RUN_JSON).read_text()) for r in runs]
    return wall, details


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--algorithm", default="tiny_slam")
    parser.add_argument("--length", type=float, default=20.0, help="synthetic path length, m")
    parser.add_argument("--output", type=Path, help="keep the results here (default: a temp dir)")
    args = parser.parse_args()
    os.environ.setdefault("SLAM_BENCH_DOMAIN_BASE", "70")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with tempfile.TemporaryDirectory(prefix="bench_parallel.") as tmp:
        root = args.output or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        from slam_bench.datasets.synthetic import SyntheticOptions, generate

        for jobs in (1, 2):  # warm the generator's cache for both output folders
            generate(
                root / f"jobs-{jobs}" / layout.SEQUENCES_DIR / "synth",
                SyntheticOptions.from_dict({"length": args.length, "seed": 11}),
            )
        wall1, runs1 = run_matrix(root, 1, args)
        wall2, runs2 = run_matrix(root, 2, args)
    speedup = wall1 / wall2
    startup = [r["timings"].get("playback_started_s") for r in runs1 + runs2]
    startup = [s for s in startup if isinstance(s, (int, float))]
    per_run1 = [r["wall_time_s"] for r in runs1]
    per_run2 = [r["wall_time_s"] for r in runs2]
    print(
        f"{args.runs} runs of {args.algorithm} on a {args.length:g} m synthetic sequence,"
        f" {os.cpu_count()} CPUs"
    )
    print(f"  --jobs 1: {wall1:6.1f} s wall (per run {statistics.mean(per_run1):.1f} s)")
    print(f"  --jobs 2: {wall2:6.1f} s wall (per run {statistics.mean(per_run2):.1f} s)")
    print(f"  speed-up {speedup:.2f}x, parallel efficiency {speedup / 2:.0%}")
    if startup:
        print(
            f"  start-up overhead (run start -> first scan): median"
            f" {statistics.median(startup):.2f} s, max {max(startup):.2f} s"
            f" over {len(startup)} runs"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
