"""`slam-bench compare BASELINE_DIR CANDIDATE_DIR [--thresholds FILE]`: the regression gate.

Exit 0 when no threshold is crossed, 1 when one is, 2 on bad input (cli/main.py). The logic
lives in slam_bench/compare/; this only parses flags and prints where the outputs went.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TextIO


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "baseline", metavar="BASELINE_DIR", type=Path, help="the accepted results folder"
    )
    parser.add_argument(
        "candidate", metavar="CANDIDATE_DIR", type=Path, help="the results folder of the change"
    )
    add_gate_arguments(parser)
    parser.add_argument(
        "--output",
        "-o",
        type=Path,
        metavar="DIR",
        help="where to write index.html, junit.xml and compare.md (default: CANDIDATE_DIR/compare)",
    )


def add_gate_arguments(parser: argparse.ArgumentParser) -> None:
    """--thresholds, shared with `orchestrate --baseline`."""
    parser.add_argument(
        "--thresholds",
        type=Path,
        metavar="FILE",
        help="YAML of per-metric limits (docs/compare.md); without it nothing "
        "is gated and the exit code is 0",
    )


def run(args: argparse.Namespace) -> int:
    return gate(args.baseline, args.candidate, args.thresholds, args.output)


def gate(
    baseline: Path,
    candidate: Path,
    thresholds: Path | None,
    output: Path | None,
    out: TextIO | None = None,
) -> int:
    """Compare, write the outputs, print the verdict and their paths; the gate's exit code."""
    from slam_bench.compare.comparison import FAILED
    from slam_bench.compare.outputs import HTML, JUNIT, MARKDOWN, compare_folders
    from slam_bench.compare.text import headline

    out = out or sys.stdout
    comparison, folder = compare_folders(baseline, candidate, thresholds, output)
    print(f"compare: {headline(comparison)}", file=out)
    for cell, row, verdict in comparison.verdicts:
        if verdict.status == FAILED:
            print(f"  FAIL {cell.label} {row.key}: {verdict.message}", file=out)
    for name in (MARKDOWN, JUNIT, HTML):
        print(f"  {folder / name}", file=out)
    return comparison.exit_code
