"""Reading speed of the sequence readers, in scans per second.

    .venv/bin/python benchmarks/bench_readers.py [--scans 5000] [--beams 1040]

Builds a Stata-like ROS 1 bag (LaserScan on /base_scan, tf odom_combined -> base_link at
twice the scan rate, /base_odometry/odom) in a temporary folder, then times one pass of
scans(), odometry() (from tf, preset mit_stata) and events() over it; then intel-raw-part
(CARMEN) and ccny-demo (the record-walk fallback) from ../shared/datasets when present.
Peak RSS after the big-bag passes shows that streaming holds no whole sequence in memory.
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from slam_bench.core.types import LaserScan, OdomSample
from slam_bench.datasets.open import open_sequence
from slam_bench.datasets.stata_bag import write_stata_bag

DATASETS = Path(__file__).resolve().parents[2] / "shared" / "datasets"


def stata_events(n_scans: int, beams: int) -> Iterator[LaserScan | OdomSample]:
    rng = np.random.default_rng(0)
    base = rng.uniform(0.5, 25.0, beams).astype(np.float32)
    for i in range(n_scans):
        t = 1_300_000_000.0 + i / 40.0
        for k in (0, 1):
            s = t + k / 80.0
            yield OdomSample(s, 0.01 * i, 0.0, math.sin(i / 500.0))
        yield LaserScan(
            t + 0.001, np.roll(base, i), -2.2689, 0.004363, 0.023, 60.0, "base_laser_link"
        )


def timed(label: str, count_what: str, run: Callable[[], Iterator[object]]) -> None:
    t0 = time.perf_counter()
    n = sum(1 for _ in run())
    dt = time.perf_counter() - t0
    print(f"  {label:<44} {n:7d} {count_what:<6} {dt:7.2f} s  {n / dt:10.0f} {count_what}/s")


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scans", type=int, default=5000)
    ap.add_argument("--beams", type=int, default=1040)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_readers_") as tmp:
        bag = Path(tmp) / "stata-like.bag"
        t0 = time.perf_counter()
        write_stata_bag(bag, stata_events(args.scans, args.beams))
        mb = bag.stat().st_size / 1e6
        print(
            f"Stata-like ROS 1 bag: {args.scans} scans x {args.beams} beams, {mb:.0f} MB, "
            f"written in {time.perf_counter() - t0:.1f} s; RSS after writing {peak_rss_mb():.0f} MB"
        )
        t0 = time.perf_counter()
        seq = open_sequence(bag, preset="mit_stata")
        print(f"  open_sequence (sniff, sha256, tf probes)   {time.perf_counter() - t0:7.2f} s")
        rss_before = peak_rss_mb()
        timed("scans()", "scans", seq.scans)
        timed("odometry() from /tf", "poses", seq.odometry)
        timed("events() scans + tf odometry", "events", seq.events)
        print(
            f"  peak RSS {peak_rss_mb():.0f} MB (before the passes {rss_before:.0f} MB; "
            f"all scans as float32 would be {args.scans * args.beams * 4 / 1e6:.0f} MB)"
        )
    if DATASETS.is_dir():
        print("CARMEN intel-raw-part:")
        seq = open_sequence(DATASETS / "intel-raw-part")
        timed("scans()", "scans", seq.scans)
        timed("events()", "events", seq.events)
        print("ccny-demo (record-walk fallback):")
        t0 = time.perf_counter()
        seq = open_sequence(DATASETS / "ccny-demo")
        print(f"  open_sequence (walks the bag once)          {time.perf_counter() - t0:7.2f} s")
        timed("scans()", "scans", seq.scans)
        print("deutsches-museum-tiny (MultiEchoLaserScan):")
        seq = open_sequence(DATASETS / "deutsches-museum-tiny")
        timed("scans()", "scans", seq.scans)


if __name__ == "__main__":
    main()
