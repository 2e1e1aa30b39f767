"""Do the recorder and the evaluator stay flat in memory as a run grows? Their peak RSS on the
large synthetic floor (odom_slam, rate 0, default map period and budget), played for a first
part of its length and whole (2,954 s, 2.1 km).

    python benchmarks/bench_memory.py [--output DIR] [--sequence-dir DIR] [--short-s 1000]

The short part still drives the whole outer ring (~700 m), so the map spans the building at
both lengths: what differs is the number of scans, poses and map updates. Peak RSS is the
orchestrator's sampler's (every 0.5 s, the process and its children: resources.json
harness_peak_rss_by_process). Target: the same peak within 20 % at both lengths. The evaluator
runs inside the recorder's process (recorder.py --evaluate), so the recorder's figure holds
both; runs of a checkout where it was a process of its own also print its row.
ROS_DOMAIN_IDs: SLAM_BENCH_DOMAIN_BASE (default 40) for the short run, the next for the long.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import large_floor_run  # noqa: E402

from slam_bench.results import layout  # noqa: E402

TOLERANCE = 0.20


def peaks(run_dir: Path) -> tuple[dict[str, int | None], int, float]:
    res = json.loads((run_dir / layout.RESOURCES_JSON).read_text())
    return (res.get("harness_peak_rss_by_process") or {}, int(res["scans_processed"]),
            float(res["sequence_duration_s"] or 0.0))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, help="keep the runs here (default: a temp dir)")
    parser.add_argument("--long-output", type=Path,
                        help="results folder of the whole-length run (bench_storage.py's may "
                             "be reused: same run)")
    parser.add_argument("--sequence-dir", type=Path, help="the generated large floor (cached)")
    parser.add_argument("--short-s", type=float, default=1000.0,
                        help="seconds of the sequence the short run plays")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_memory.") as tmp:
        root = args.output or Path(tmp)
        seq_dir = args.sequence_dir or root / "large-floor"
        base = int(os.environ.get("SLAM_BENCH_DOMAIN_BASE", "40"))
        os.environ["SLAM_BENCH_DOMAIN_BASE"] = str(base)
        short = large_floor_run.run(root / "short", seq_dir, duration=args.short_s)
        os.environ["SLAM_BENCH_DOMAIN_BASE"] = str(base + 1)
        long = large_floor_run.run(args.long_output or root / "long", seq_dir)
        (p_short, n_short, d_short), (p_long, n_long, d_long) = peaks(short), peaks(long)
        print(f"short: {n_short} scans, {d_short:.0f} s of sequence; long: {n_long} scans, "
              f"{d_long:.0f} s")
        worst = 0.0
        for name in ("recorder", "evaluator", "player"):
            a, b = p_short.get(name), p_long.get(name)
            if name == "evaluator" and name not in p_short and name not in p_long:
                continue  # in the recorder's process
            if not a or not b:
                print(f"{name:9s} peak RSS not recorded")
                continue
            growth = b / a - 1.0
            if name != "player":
                worst = max(worst, abs(growth))
            print(f"{name:9s} peak RSS short {a / 1e6:7.1f} MB, long {b / 1e6:7.1f} MB "
                  f"({growth * 100:+.1f} %)")
        print(f"recorder and evaluator: worst change {worst * 100:.1f} % (target <= "
              f"{TOLERANCE * 100:g} %): {'met' if worst <= TOLERANCE else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
