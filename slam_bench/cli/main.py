"""`slam-bench <subcommand>`: one console script; each subcommand lives in its own module.

Modules are imported lazily so `slam-bench synth` never pays for rclpy or matplotlib.
User errors (SlamBenchError) become one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from slam_bench.errors import SlamBenchError

SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "orchestrate": ("slam_bench.cli.orchestrate_cmd", "run the benchmark matrix from a config"),
    "convert": ("slam_bench.cli.convert_cmd", "convert any readable sequence to a ROS 2 MCAP bag"),
    "synth": ("slam_bench.cli.synth_cmd", "generate the synthetic Stata-like sequence"),
    "evaluate": ("slam_bench.cli.evaluate_cmd", "compute map and trajectory metrics for files"),
    "report": ("slam_bench.cli.report_cmd", "regenerate the HTML report of a results folder"),
    "compare": ("slam_bench.cli.compare_cmd", "compare two results folders; gate on thresholds"),
    "monitor": ("slam_bench.cli.monitor_cmd", "show the live metrics of a running benchmark"),
    "serve": ("slam_bench.cli.serve_cmd", "run the testing service (web pages and JSON API)"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="slam-bench", description="2D laser SLAM benchmark")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        if only is not None and name != only:
            sub.add_parser(name, help=help_text)
            continue
        sp = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module_name).add_arguments(sp)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    chosen = argv[0] if argv and argv[0] in SUBCOMMANDS else None
    args = build_parser(only=chosen).parse_args(argv)
    module = importlib.import_module(SUBCOMMANDS[args.command][0])
    try:
        return int(module.run(args) or 0)
    except SlamBenchError as exc:
        # One line per problem: several (e.g. one per unreadable sequence) come as lines.
        for line in str(exc).splitlines() or [type(exc).__name__]:
            print(f"slam-bench {args.command}: error: {line}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"slam-bench {args.command}: interrupted", file=sys.stderr)
        return 130


def orchestrate_main() -> int:
    """`ros2 run slam_bench orchestrate ...` is `slam-bench orchestrate ...`."""
    return main(["orchestrate", *sys.argv[1:]])


def monitor_main() -> int:
    """`ros2 run slam_bench monitor ...` is `slam-bench monitor ...` (ROS_DOMAIN_ID from env)."""
    return main(["monitor", *without_ros_args(sys.argv[1:])])


def without_ros_args(argv: list[str]) -> list[str]:
    """argv less a `--ros-args ... [--]` block, which `ros2 run` may append."""
    if "--ros-args" not in argv:
        return list(argv)
    start = argv.index("--ros-args")
    rest = argv[start + 1 :]
    return argv[:start] + (rest[rest.index("--") + 1 :] if "--" in rest else [])


if __name__ == "__main__":
    sys.exit(main())
