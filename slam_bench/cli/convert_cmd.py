"""`slam-bench convert IN OUT`: any readable sequence -> a ROS 2 MCAP bag (datasets/convert.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

from slam_bench.cli.numbers import finite
from slam_bench.datasets.presets import PRESETS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "input", type=Path, help="bag, ROS 2 bag folder, CARMEN log or dataset folder"
    )
    parser.add_argument("output", type=Path, help="new ROS 2 bag folder to write (must not exist)")
    parser.add_argument("--preset", choices=sorted(PRESETS), help="known topic/frame layout")
    parser.add_argument(
        "--scan-topic", help="laser topic (default: first LaserScan/MultiEchoLaserScan)"
    )
    parser.add_argument("--odom-topic", help="nav_msgs/Odometry topic (default: first one)")
    parser.add_argument("--odom-frame", help="odometry frame of a tf chain odom -> base")
    parser.add_argument("--base-frame", help="robot base frame")
    parser.add_argument("--laser-frame", help="laser frame (default: the scans' frame_id)")
    parser.add_argument("--reference", type=Path, help="TUM reference trajectory to include")
    parser.add_argument("--max-range", type=float, help="metres; replaces every scan's range_max")
    parser.add_argument("--name", help="sequence name (default: from the input path)")


def run(args: argparse.Namespace) -> int:
    finite(args.max_range, "--max-range", minimum=0.0, strict=True)
    from slam_bench.datasets.convert import convert_to_mcap
    from slam_bench.datasets.open import open_sequence

    seq = open_sequence(
        args.input,
        preset=args.preset,
        scan_topic=args.scan_topic,
        odom_topic=args.odom_topic,
        odom_frame=args.odom_frame,
        base_frame=args.base_frame,
        laser_frame=args.laser_frame,
        reference=args.reference,
        name=args.name,
        max_range=args.max_range,
    )
    rep = convert_to_mcap(seq, args.output)
    ref = f", {rep.reference_poses} reference poses" if rep.reference_poses else ""
    print(
        f"{rep.out}: {rep.scans} scans, {rep.odometry} odometry samples{ref}"
        f" (from {seq.meta.format})"
    )
    for note in seq.meta.notes:
        print(f"  note: {note}")
    return 0
