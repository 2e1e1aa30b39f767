"""`slam-bench monitor`: watch the live metrics of a running benchmark from a terminal.

Each run has its own ROS_DOMAIN_ID (run.json names it); --domain-id picks the one to watch.
Discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless already set).
"""
from __future__ import annotations

import argparse
import os

from slam_bench.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--domain-id", type=int, default=None,
                        help="ROS_DOMAIN_ID of the run to watch (default: the environment's)")
    parser.add_argument("--updates", type=int, default=0,
                        help="exit after this many status updates (0 = until Ctrl-C)")
    parser.add_argument("--timeout", type=float, default=0.0,
                        help="exit after this many seconds (0 = until Ctrl-C)")


def run(args: argparse.Namespace) -> int:
    if args.domain_id is not None:
        if not 0 <= args.domain_id <= 232:
            raise ConfigError(f"--domain-id {args.domain_id} is outside 0..232")
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from slam_bench.nodes.monitor import run_monitor  # rclpy only once the domain is set

    return run_monitor(updates=args.updates, timeout_s=args.timeout)
