"""`slam-bench orchestrate CONFIG.yaml`: run the benchmark matrix of a config file.

Flags override the file so one config serves a quick check (--iterations 1) and the full run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from slam_bench.cli.compare_cmd import add_gate_arguments, gate
from slam_bench.errors import ConfigError

DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "config" / "default.yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "config",
        nargs="?",
        type=Path,
        default=None,
        help="benchmark YAML (default: the packaged config/default.yaml)",
    )
    parser.add_argument(
        "--output",
        "-o",
        type=Path,
        default=Path("results"),
        help="results folder (default: ./results)",
    )
    parser.add_argument("--iterations", type=int, help="runs per sequence x algorithm")
    parser.add_argument("--jobs", "-j", type=int, help="runs at the same time (local executor)")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="skip runs that already finished ok with the same config and inputs",
    )
    parser.add_argument("--executor", choices=("local", "dask"), help="where runs execute")
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786"
    )
    parser.add_argument("--no-report", action="store_true", help="do not build the HTML report")
    parser.add_argument(
        "--progress",
        choices=("auto", "plain", "off"),
        default="auto",
        help="live progress of the runs in flight: auto = a live display on a "
        "terminal, plain lines otherwise (default)",
    )
    parser.add_argument(
        "--baseline",
        type=Path,
        metavar="DIR",
        help="after the benchmark, compare with this results folder and gate on "
        "--thresholds (`slam-bench compare`): the exit code is the gate's",
    )
    add_gate_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from slam_bench.orchestration.config import load_config
    from slam_bench.orchestration.orchestrate import orchestrate

    path = args.config or _packaged_default()
    config = load_config(path).with_overrides(
        iterations=args.iterations, jobs=args.jobs, executor=args.executor, scheduler=args.scheduler
    )
    if args.baseline is not None:
        _check_gate(args)
    elif args.thresholds is not None:
        raise ConfigError("--thresholds needs --baseline DIR (the results to compare with)")
    code = orchestrate(
        config, args.output, resume=args.resume, report=not args.no_report, progress=args.progress
    )
    if args.baseline is None or code != 0:
        return code
    return gate(args.baseline, args.output, args.thresholds, None)


def _check_gate(args: argparse.Namespace) -> None:
    """Bad gate input stops before the benchmark, not after it (exit 2)."""
    from slam_bench.compare.outputs import check_gate_inputs

    if args.baseline.resolve() == args.output.resolve():
        raise ConfigError(
            f"--baseline {args.baseline}: is the --output folder, which the "
            "benchmark would overwrite"
        )
    check_gate_inputs(args.baseline, args.thresholds)


def _packaged_default() -> Path:
    """config/default.yaml of the source tree, else of share/slam_bench (pip or colcon)."""
    import sys

    package = Path(__file__).resolve().parents[1]
    candidates = [
        DEFAULT_CONFIG,
        package.parents[3] / "share" / "slam_bench" / "config" / "default.yaml",
        Path(sys.prefix) / "share" / "slam_bench" / "config" / "default.yaml",
    ]
    return next((p for p in candidates if p.is_file()), DEFAULT_CONFIG)
