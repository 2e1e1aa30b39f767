"""Do the recorder and the evaluator stay flat in memory as a run grows? Their peak RSS on the
large synthetic floor (odom_slam, rate 0, default map period and budget), played for a first
part of its length and whole (2,954 s, 2.1 km).

    python benchmarks/bench_memory.py [--output DIR] [--long-output DIR] [--sequence-dir DIR]
                                      [--short-s 1000] [--save FILE] [--before FILE]
                                      [--exact-odometry]

The short part still drives the whole outer ring (~700 m), so the map spans the building at both
lengths; but odom_slam's map is the odometry's, and its drift keeps widening it (measured: 19.5
M cells at 1,000 s, 22.4 M at 2,200 s), so the long run's map is larger. Peak RSS is the
orchestrator's sampler's (every 0.5 s, the process and its children), or wait4's exact figure
where larger (a peak in the last half second, which the sampler misses: resources.json
harness_peak_rss_by_process: whatever harness processes the run had, so a build that merges the
recorder and the evaluator is measured the same way). Target: the same peak within 20 % at both
lengths, for the harness process (nodes/harness.py: the player and the recorder in one, in
every mode; older builds: every harness process but the player, or the player where the
recorder ran in it). The final map's size is
printed beside each run, and each peak per million map cells: the recorder and the evaluator
hold a few copies of the map, memory no harness can avoid, so a peak that grows with the map,
not with the scans, is still flat in what the run's length adds. `--exact-odometry` generates
the floor with odometry free of error (scale, heading bias and noise all 0; its own
--sequence-dir): odom_slam's map is then the floor itself at both lengths, so what is left of
the growth is what the harness holds per scan, which is what this benchmark is after (measured
at 6b8630d, quiet machine: both maps 4,397 x 3,468; recorder, which evaluates too, 652.3 MB at
1,000 s and 645.1 MB at 2,954 s, -1.1 %; 29.5 min for both runs and the generation).

`--save FILE` writes the figures as JSON; `--before FILE` (another build's --save) prints its
figures beside today's.
ROS_DOMAIN_IDs: SLAM_BENCH_DOMAIN_BASE (default 40) for the short run, the next for the long.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

import large_floor_run  # noqa: E402

from slam_bench.results import layout  # noqa: E402

TOLERANCE = 0.20
PLAYER = "player"  # not held to the target: it streams the bag, its buffers are the reader's


def figures(run_dir: Path) -> dict[str, Any]:
    """Peak RSS by harness process, scans, sequence seconds and the final map's cells."""
    res = json.loads((run_dir / layout.RESOURCES_JSON).read_text())
    meta = yaml.safe_load((run_dir / layout.FINAL_MAP_YAML).read_text())
    with open(run_dir / meta["image"], "rb") as fh:  # P5 header: the size without the pixels
        width, height = (int(v) for v in fh.read(64).split()[1:3])
    return {
        "peak_rss": res.get("harness_peak_rss_by_process") or {},
        "scans": int(res["scans_processed"]),
        "sequence_s": float(res["sequence_duration_s"] or 0.0),
        "map_cells": width * height,
        "map_size": f"{width} x {height}",
    }


def compare(
    short: dict[str, Any], long: dict[str, Any], before: dict[str, Any] | None
) -> dict[str, Any]:
    """Print the two lengths side by side (and another build's, if given); the figures."""
    print(
        f"short: {short['scans']} scans, {short['sequence_s']:.0f} s of sequence, final map "
        f"{short['map_size']}; long: {long['scans']} scans, {long['sequence_s']:.0f} s, "
        f"final map {long['map_size']} ({long['map_cells'] / short['map_cells'] - 1:+.1%} "
        f"cells)"
    )
    names = sorted(set(short["peak_rss"]) | set(long["peak_rss"]), key=lambda n: (n == PLAYER, n))
    # a player of its own (older builds) holds no map, unless the recorder ran in its process
    # (then the only harness process), when it is what this measures
    judged = [n for n in names if n != PLAYER] or names
    worst = 0.0
    growth_by: dict[str, float | None] = {}
    for name in names:
        a, b = short["peak_rss"].get(name), long["peak_rss"].get(name)
        if not a or not b:
            print(f"{name:9s} peak RSS not recorded")
            growth_by[name] = None
            continue
        growth = b / a - 1.0
        growth_by[name] = growth
        if name in judged:
            worst = max(worst, abs(growth))
        line = (
            f"{name:9s} peak RSS short {a / 1e6:7.1f} MB, long {b / 1e6:7.1f} MB "
            f"({growth * 100:+.1f} %); per M map cells {a / short['map_cells']:.1f} / "
            f"{b / long['map_cells']:.1f} MB"
        )
        old = (before or {}).get("long", {}).get("peak_rss", {}).get(name)
        old_short = (before or {}).get("short", {}).get("peak_rss", {}).get(name)
        if old and old_short:
            line += f"; before: short {old_short / 1e6:.1f} MB, long {old / 1e6:.1f} MB"
        print(line)
    verdict = "met" if worst <= TOLERANCE else "NOT met"
    which = (
        "the player, the recorder in it"
        if judged == [PLAYER]
        else "harness processes but the player"
    )
    line = f"{which}: worst change {worst * 100:.1f} % (target <= {TOLERANCE * 100:g} %): {verdict}"
    if before and before.get("worst") is not None:
        line += f"; before: {before['worst'] * 100:.1f} % ({before.get('label', '?')})"
    print(line)
    return {"short": short, "long": long, "growth": growth_by, "worst": worst}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, help="keep the runs here (default: a temp dir)")
    parser.add_argument(
        "--long-output",
        type=Path,
        help="results folder of the whole-length run (bench_storage.py's may be reused: same run)",
    )
    parser.add_argument("--sequence-dir", type=Path, help="the generated large floor (cached)")
    parser.add_argument(
        "--short-s", type=float, default=1000.0, help="seconds of the sequence the short run plays"
    )
    parser.add_argument("--save", type=Path, help="write the figures here (JSON)")
    parser.add_argument(
        "--before", type=Path, help="figures another build saved (--save): printed beside today's"
    )
    parser.add_argument("--label", default=None, help="what --save calls this build")
    parser.add_argument(
        "--exact-odometry",
        action="store_true",
        help="odometry without error, so the map does not grow with drift",
    )
    args = parser.parse_args()
    before = json.loads(args.before.read_text()) if args.before else None
    with tempfile.TemporaryDirectory(prefix="bench_memory.") as tmp:
        root = args.output or Path(tmp)
        seq_dir = args.sequence_dir or root / "large-floor"
        base = int(os.environ.get("SLAM_BENCH_DOMAIN_BASE", "40"))
        os.environ["SLAM_BENCH_DOMAIN_BASE"] = str(base)
        short = large_floor_run.run(
            root / "short", seq_dir, duration=args.short_s, exact_odometry=args.exact_odometry
        )
        os.environ["SLAM_BENCH_DOMAIN_BASE"] = str(base + 1)
        long = large_floor_run.run(
            args.long_output or root / "long", seq_dir, exact_odometry=args.exact_odometry
        )
        uptime = subprocess.run(["uptime"], capture_output=True, text=True, check=False)
        print(f"uptime: {uptime.stdout.strip()}")
        result = compare(figures(short), figures(long), before)
    if args.save:
        result["label"] = args.label or str(large_floor_run.REPO)
        args.save.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
