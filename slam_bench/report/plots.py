"""Figures of the report (matplotlib, Agg, no global pyplot state): one plot per metric laid out
as the paper's figures 4-7, and trajectory plots over the ground-truth floor plan."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from slam_bench.core.geometry import compose
from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.core.types import Trajectory
from slam_bench.protocol import OCCUPIED_ALL_CELLS
from slam_bench.report import aggregate as agg
from slam_bench.report.loading import Results
from slam_bench.report.map_images import grid_image
from slam_bench.report.stats import CI_LEVEL, Summary
from slam_bench.results.atomic import write_bytes

DPI = 110


@dataclass(frozen=True)
class MetricPlot:
    key: str
    title: str
    ylabel: str
    log: bool
    reference_only: bool = False  # only sequences that have a reference trajectory
    bounds: tuple[float, float] | None = None  # the metric's range: intervals are cut to it


METRIC_PLOTS = (
    MetricPlot("ate_rmse", "Trajectory RMSE (ATE)", "ATE RMSE [m]", True, True),
    MetricPlot(
        "occupied_proportion",
        "Proportion of occupied cells",
        "occupied cells / known cells [fraction]",
        False,
        bounds=(0.0, 1.0),
    ),
    MetricPlot(  # the paper's reading, unknown as free: it depends on the canvas (metrics.md)
        OCCUPIED_ALL_CELLS,
        "Proportion of occupied cells, over all cells",
        "occupied cells / all cells [fraction]",
        False,
        bounds=(0.0, 1.0),
    ),
    MetricPlot("corners", "Number of corners", "corners [count]", True),
    MetricPlot("enclosed_areas", "Number of enclosed areas", "enclosed areas [count]", True),
)


def save_figure(fig: Figure, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    write_bytes(path, buf.getvalue())


def metric_plot(results: Results, spec: MetricPlot, path: Path) -> bool:
    """Paper fig. 4-7 layout: x groups the algorithms by sequence, each point the mean with its
    t-interval over the ok runs. False (and no file) when no sequence qualifies."""
    seqs = [
        s
        for s in results.sequence_names
        if not spec.reference_only or results.sequences[s].has_reference
    ]
    algs = results.algorithms
    if not seqs or not algs:
        return False
    colours = agg.colours(algs)
    width = 0.8 / len(algs)
    fig = Figure(figsize=(max(6.0, 1.1 + 0.55 * len(seqs) * len(algs)), 4.2))
    ax = fig.add_subplot()
    lows, highs, zero_seen = [], [], False
    for g, seq in enumerate(seqs):
        for i, alg in enumerate(algs):
            x = g + (i - (len(algs) - 1) / 2.0) * width
            s = agg.cell_summary(results, seq, alg, agg.metric(spec.key))
            ax.annotate(
                f"{s.n}/{s.n_total}",
                (x, 0.0),
                xycoords=("data", "axes fraction"),
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                fontsize=7,
                color=colours[alg],
            )
            if s.mean is None:
                continue
            vals = np.asarray(s.values)
            zero_seen |= bool(np.any(vals <= 0))
            ax.plot(
                np.full(len(vals), x + width * 0.22),
                vals,
                linestyle="none",
                marker=".",
                markersize=4,
                color=colours[alg],
                alpha=0.45,
            )
            _point(ax, x, s, colours[alg], spec.bounds)
            low, high = s.ci_low, s.ci_high
            if spec.bounds is not None and low is not None and high is not None:
                low, high = max(low, spec.bounds[0]), min(high, spec.bounds[1])
            lows += [v for v in (low, *vals) if v is not None]
            highs += [v for v in (high, *vals) if v is not None]
    for g in range(1, len(seqs)):
        ax.axvline(g - 0.5, color="#cccccc", linewidth=0.8)
    ax.set_xticks(range(len(seqs)), seqs)
    ax.set_xlim(-0.5, len(seqs) - 0.5)
    ax.set_xlabel("sequence (algorithms grouped per sequence)")
    ylabel = spec.ylabel
    if spec.log and highs:
        ylabel = _log_axis(ax, lows, highs, zero_seen, ylabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{spec.title}: mean and {CI_LEVEL:.0%} t-interval over ok runs", fontsize=10)
    ax.grid(axis="y", which="both", alpha=0.25)
    handles = [
        Line2D([], [], color=colours[a], marker="o", linestyle="none", label=a) for a in algs
    ]
    handles.append(
        Line2D(
            [], [], color="#777777", marker=".", linestyle="none", alpha=0.6, label="single runs"
        )
    )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        title="algorithm",
        title_fontsize=8,
        frameon=False,
    )
    fig.text(
        0.01,
        -0.04,
        "numbers at the bottom: ok runs / all runs; hollow marker: a single run (no interval)",
        fontsize=7,
        color="#555555",
    )
    save_figure(fig, path)
    return True


def _point(ax, x: float, s: Summary, colour: str, bounds: tuple[float, float] | None) -> None:
    if s.mean is None:
        return
    if s.ci_low is None or s.ci_high is None:
        ax.plot([x], [s.mean], marker="o", markerfacecolor="white", color=colour, markersize=6)
        return
    low, high = s.ci_low, s.ci_high
    if bounds is not None:
        low, high = max(low, bounds[0]), min(high, bounds[1])
    err = np.array([[s.mean - low], [high - s.mean]])
    ax.errorbar(
        [x], [s.mean], yerr=err, fmt="o", color=colour, capsize=4, markersize=6, linewidth=1.4
    )


def _log_axis(ax, lows: list[float], highs: list[float], zero_seen: bool, label: str) -> str:
    """Log y as the paper; a metric that is 0 somewhere gets symlog (linear below 1)."""
    top = max(highs) * 1.6
    if zero_seen:
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(0.0 if min(lows) >= 0 else min(lows) * 1.2, max(top, 2.0))
        _plain_log_ticks(ax)
        return label + " (log; linear below 1)"
    positive = [v for v in lows if v > 0]
    ax.set_yscale("log", nonpositive="clip")
    ax.set_ylim(min(positive) / 1.6, top)
    _plain_log_ticks(ax)
    return label + " (log scale)"


def _plain_log_ticks(ax) -> None:
    """Tick labels 0.1, 20, 60 rather than 10^-1, 2×10^1: read off directly. Over less than
    a decade every minor tick is labelled, else only the 2s and 5s."""
    lo, hi = ax.get_ylim()
    narrow = lo > 0 and hi / lo < 12
    plain = FuncFormatter(lambda v, _pos: f"{v:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(
        FuncFormatter(lambda v, _pos: f"{v:g}" if narrow or f"{v:.1e}"[0] in "25" else "")
    )


def align_for_display(estimate: Trajectory, transform: np.ndarray | None) -> np.ndarray:
    """Estimated poses (n, 3), moved by the ATE alignment so they overlay the reference."""
    poses = np.column_stack([estimate.xy, estimate.yaw])
    return poses if transform is None else compose(np.asarray(transform, float), poses)


def draw_background(ax, grid: OccupancyGrid) -> None:
    """A map under a trajectory, in world metres (unknown white). Origin yaw is ignored:
    map_server maps of these benchmarks have yaw 0."""
    img = grid_image(grid)
    x0, y0 = grid.origin_x, grid.origin_y
    ax.imshow(
        img,
        cmap="gray",
        vmin=0,
        vmax=255,
        interpolation="nearest",
        extent=(x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution),
        alpha=0.9,
        zorder=0,
    )


@dataclass
class TrackLine:
    label: str
    xy: np.ndarray
    colour: str
    style: str = "-"
    width: float = 1.4


def trajectory_plot(
    lines: list[TrackLine],
    background: OccupancyGrid | None,
    title: str,
    path: Path,
    note: str | None = None,
) -> None:
    fig = Figure(figsize=(7.0, 5.6))
    ax = fig.add_subplot()
    if background is not None:
        draw_background(ax, background)
    for ln in lines:
        ax.plot(
            ln.xy[:, 0],
            ln.xy[:, 1],
            ln.style,
            color=ln.colour,
            linewidth=ln.width,
            label=ln.label,
            zorder=2,
        )
        ax.plot(ln.xy[:1, 0], ln.xy[:1, 1], "o", color=ln.colour, markersize=4, zorder=3)
    if lines:  # zoom on the tracks: a floor plan can be far larger than a short run
        pts = np.concatenate([ln.xy for ln in lines])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = max(2.0, 0.08 * float(np.max(hi - lo)))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.2)
    if lines:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    if note:
        fig.text(0.01, -0.02, note, fontsize=7, color="#555555")
    save_figure(fig, path)
