"""Per-cell aggregation shared by the tables and the plots, so both show the same numbers.

Only ok runs contribute values; n_total counts every run of the cell, so a failed or timed-out
run is never silently dropped from a mean: the cell says n ok / n total.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from slam_bench.report.loading import Results, RunRecord
from slam_bench.report.stats import Summary, median_index, summarize

Getter = Callable[[RunRecord], "float | None"]

ALGORITHM_PALETTE = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#393b79",
)
BASELINE = "odom_slam"
BASELINE_COLOUR = "#555555"


def cell_summary(results: Results, sequence: str, algorithm: str, get: Getter) -> Summary:
    runs = results.cell(sequence, algorithm)
    return summarize([get(r) for r in runs if r.ok], n_total=len(runs))


def metric(key: str) -> Getter:
    return lambda r: r.metric(key)


def deep(*keys: str) -> Getter:
    """A number several objects deep in metrics.json (e.g. rpe.translation.rmse)."""

    def get(r: RunRecord) -> float | None:
        v: object = r.metrics
        for k in keys:
            v = v.get(k) if isinstance(v, dict) else None
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None

    return get


def rotation_deg_in(*prefix: str) -> Getter:
    """Kümmerle rotation error in degrees (metrics.json stores radians, and maybe degrees),
    of the relations object under `prefix` (none: the per-scan trajectory's)."""

    def get(r: RunRecord) -> float | None:
        deg = deep(*prefix, "relations", "rotation_mean_deg")(r)
        if deg is not None:
            return deg
        rad = deep(*prefix, "relations", "rotation_mean")(r)
        return None if rad is None else math.degrees(rad)

    return get


rotation_deg = rotation_deg_in()


def resource(key: str, sub: str | None = None, scale: float = 1.0) -> Getter:
    def get(r: RunRecord) -> float | None:
        v = r.resources.get(key)
        if sub is not None:
            v = v.get(sub) if isinstance(v, dict) else None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return None
        return float(v) * scale

    return get


def representative_run(results: Results, sequence: str, algorithm: str) -> RunRecord | None:
    """The median ok run by ATE RMSE (lower middle for even n); without ATE, the first ok run."""
    ok = [r for r in results.cell(sequence, algorithm) if r.ok]
    with_ate = [(r, ate) for r in ok if (ate := r.metric("ate_rmse")) is not None]
    if with_ate:
        return with_ate[median_index([ate for _, ate in with_ate])][0]
    return ok[0] if ok else None


def colours(algorithms: list[str]) -> dict[str, str]:
    """One colour per algorithm, fixed by the order of the algorithms; the baseline is grey."""
    out: dict[str, str] = {}
    others = iter(ALGORITHM_PALETTE * (len(algorithms) // len(ALGORITHM_PALETTE) + 1))
    for alg in algorithms:
        out[alg] = BASELINE_COLOUR if alg == BASELINE else next(others)
    return out
