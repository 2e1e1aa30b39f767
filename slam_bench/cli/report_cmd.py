"""`slam-bench report RESULTS_DIR`: regenerate the HTML report from the results folder alone."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "results_dir",
        metavar="RESULTS_DIR",
        type=Path,
        help="a results folder written by `slam-bench orchestrate`",
    )


def run(args: argparse.Namespace) -> int:
    from slam_bench.report.build import build_report

    index = build_report(args.results_dir)
    print(index)
    return 0
