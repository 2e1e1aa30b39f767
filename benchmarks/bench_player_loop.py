"""The player's own Python per scan, DDS taken out: how much of the harness's CPU is ours to cut.

    python benchmarks/bench_player_loop.py [--length 100] [--sequence BAG] [--rounds 3]

A real PlayerNode and Playback replay the default benchmark's synthetic sequence (seed 1,
--length m; or --sequence) in lockstep, with the publishers' publish replaced by a no-op and
the SLAM's answer to each scan handed to the pose callback as the raw bytes a PoseStamped
would arrive as: every line of the player's per-scan path runs (reading and decoding the bag,
the event loop, the CDR messages, the pose callback, the pose stream) except DDS itself. It
prints the CPU per scan with the events read ahead in batches (player.read_ahead, what the
player does) and one at a time, in interleaved rounds, and their ratio.
benchmarks/bench_dds_floor.py measures the DDS part; bench_harness.py the whole.
ROS_DOMAIN_ID: SLAM_BENCH_DOMAIN_BASE (default 21); nothing is sent.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, no install

from benchmarks.bench_common import rotated_rounds

MODES = ("read ahead", "one at a time")


def _replay(sequence: str, mode: str) -> float:
    """One replay in this process: CPU ms per scan."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from slam_bench.nodes import lifecycle
    from slam_bench.nodes import player as P

    with tempfile.TemporaryDirectory(prefix="bench_player_loop.") as tmp:
        args = P.build_parser().parse_args(
            [
                "--sequence",
                sequence,
                "--poses-out",
                str(Path(tmp) / "poses.tum"),
                "--settle",
                "0",
                "--soft-wait",
                "0",
            ]
        )
        seq = P.open_from_args(args)
        stop = lifecycle.init_ros([])
        node = P.PlayerNode(args)
        for pub in (node.scan_pub, node.odom_pub, node.clock_pub, node.tf_pub):
            if pub is not None:
                pub.publish = lambda _raw: None  # type: ignore[method-assign]
        node.scan_pub.get_subscription_count = lambda: 1  # type: ignore[method-assign]
        node.odom_pub.get_subscription_count = lambda: 1  # type: ignore[method-assign]
        node.poses.matched = lambda: True  # type: ignore[method-assign]
        answer = PoseStamped()

        def wait_answer(ns: int, timeout_s: float, flag: lifecycle.StopFlag) -> bool:
            answer.header.stamp.sec, answer.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            node.poses._on_msg(serialize_message(answer))
            return P.PlayerNode.wait_answer(node, ns, timeout_s, flag)

        node.wait_answer = wait_answer  # type: ignore[method-assign]
        playback = P.Playback(node, args, stop)
        events = P.read_ahead(seq.events()) if mode == MODES[0] else seq.events()
        c0 = time.process_time()
        playback.run(events, seq.laser_pose)
        cpu = time.process_time() - c0
        node.close_stream()
        lifecycle.shutdown(node)
        return 1e3 * cpu / max(1, playback.scans_published)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--length", type=float, default=100.0, help="synthetic path, m")
    p.add_argument("--sequence", default=None, help="a bag instead of the synthetic one")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--one", default=None, help=argparse.SUPPRESS)  # child: one replay
    args = p.parse_args()
    if args.one is not None:
        print(f"{_replay(args.sequence, args.one):.5f}")
        return 0
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=os.environ.get("SLAM_BENCH_DOMAIN_BASE", "21"),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    with tempfile.TemporaryDirectory(prefix="bench_player_loop.") as tmp:
        sequence = args.sequence
        if sequence is None:
            from slam_bench.datasets.synthetic import SyntheticOptions, generate

            gen = generate(
                Path(tmp) / "sequence",
                SyntheticOptions.from_dict({"length": args.length, "seed": 1}),
            )
            sequence = str(gen.bag)
        figures: dict[str, list[float]] = {m: [] for m in MODES}
        for _k, mode in rotated_rounds(list(MODES), args.rounds):
            out = subprocess.run(
                [sys.executable, __file__, "--sequence", sequence, "--one", mode],
                env=env,
                check=True,
                text=True,
                capture_output=True,
            ).stdout
            figures[mode].append(float(out.split()[-1]))
    print(f"player's Python per scan, DDS left out ({args.rounds} rounds, median):")
    med = {m: statistics.median(v) for m, v in figures.items()}
    for mode in MODES:
        print(
            f"  {mode:14s} {med[mode]:.4f} ms/scan   rounds: "
            + ", ".join(f"{v:.4f}" for v in figures[mode])
        )
    print(f"  read ahead / one at a time: {med[MODES[0]] / med[MODES[1]]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
