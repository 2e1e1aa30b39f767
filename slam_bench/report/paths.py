"""Where the report puts each page and image inside RESULTS/report (all relative links)."""

from __future__ import annotations

from pathlib import Path

from slam_bench.report.loading import RunRecord


def run_page(report_dir: Path, run: RunRecord) -> Path:
    return report_dir / "runs" / run.sequence / run.algorithm / f"run-{run.iteration}.html"


def run_assets(report_dir: Path, run: RunRecord) -> Path:
    """Folder of a run page's images (map, GIF, trajectory plot)."""
    return report_dir / "runs" / run.sequence / run.algorithm / f"run-{run.iteration}"


def images_dir(report_dir: Path) -> Path:
    return report_dir / "img"
