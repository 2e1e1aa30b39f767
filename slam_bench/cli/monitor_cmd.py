"""`slam-bench monitor`: watch the live metrics of running benchmarks from a terminal.

Each run has its own ROS_DOMAIN_ID (run.json names it). Without --domain-id the monitor finds
the runs in flight itself (every orchestrator on this machine lists their domains in a small
file under the system temp dir, orchestration/live_registry.py) and says what it waits for
while none runs; --domain-id watches that one domain only.
Discovery stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless already set).
"""

from __future__ import annotations

import argparse
import os

from slam_bench.cli.numbers import finite
from slam_bench.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID of one run to watch (default: find every run in"
        " flight on this machine)",
    )
    parser.add_argument(
        "--updates",
        type=int,
        default=0,
        help="exit after this many status updates (0 = until Ctrl-C)",
    )
    parser.add_argument(
        "--timeout", type=float, default=0.0, help="exit after this many seconds (0 = until Ctrl-C)"
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="one JSON object per line and run (protocol.MonitorRecord) instead of the table",
    )


def run(args: argparse.Namespace) -> int:
    finite(args.timeout, "--timeout", minimum=0.0)
    if args.updates < 0:
        raise ConfigError(f"--updates {args.updates}: must be >= 0")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if args.domain_id is None:
        from slam_bench.nodes.monitor import run_auto_monitor

        return run_auto_monitor(updates=args.updates, timeout_s=args.timeout, as_json=args.json)
    if not 0 <= args.domain_id <= 232:
        raise ConfigError(f"--domain-id {args.domain_id} is outside 0..232")
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    from slam_bench.nodes.monitor import run_monitor  # rclpy only once the domain is set

    return run_monitor(updates=args.updates, timeout_s=args.timeout, as_json=args.json)
