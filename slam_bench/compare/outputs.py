"""compare_folders: read both folders and the thresholds, compare, write every output.

Everything is read and checked before anything is written, so bad input (exit 2) leaves the
output folder as it was; the outputs are written atomically, the Markdown last.
"""

from __future__ import annotations

from pathlib import Path

from slam_bench.compare.comparison import Comparison, compare_results, load_pair
from slam_bench.compare.html_page import write_html
from slam_bench.compare.junit import junit_xml
from slam_bench.compare.markdown import markdown
from slam_bench.compare.thresholds import Thresholds, load_thresholds
from slam_bench.report.loading import load_results
from slam_bench.results import layout
from slam_bench.results.atomic import ensure_dir, write_text

__all__ = ["COMPARE_DIR", "HTML", "JUNIT", "MARKDOWN", "check_gate_inputs", "compare_folders"]

COMPARE_DIR = layout.COMPARE_DIR  # default output folder, in the candidate's results folder
MARKDOWN = "compare.md"
JUNIT = "junit.xml"
HTML = "index.html"


def compare_folders(
    baseline_dir: Path,
    candidate_dir: Path,
    thresholds: Path | None = None,
    out_dir: Path | None = None,
) -> tuple[Comparison, Path]:
    """(comparison, output folder); the exit code is comparison.exit_code."""
    limits = load_thresholds(thresholds) if thresholds is not None else Thresholds(None)
    baseline, candidate = load_pair(Path(baseline_dir), Path(candidate_dir))
    comparison = compare_results(baseline, candidate, limits)
    out = ensure_dir(Path(out_dir) if out_dir is not None else Path(candidate_dir) / COMPARE_DIR)
    write_html(comparison, out)
    write_text(out / JUNIT, junit_xml(comparison))
    write_text(out / MARKDOWN, markdown(comparison))
    return comparison, out


def check_gate_inputs(baseline_dir: Path, thresholds: Path | None) -> None:
    """What `orchestrate --baseline` checks before the benchmark runs, so a typo in the
    thresholds file or a wrong baseline folder costs no run time (exit 2 at once)."""
    if thresholds is not None:
        load_thresholds(thresholds).check_directions()
    load_results(Path(baseline_dir))
