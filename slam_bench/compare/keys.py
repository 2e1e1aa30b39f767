"""Which numbers of a run are compared, under what name, and which way is better.

Every numeric leaf of a run's metrics.json and resources.json is a metric here, named by its
dotted path (`ate_rmse`, `rpe.translation.rmse`, `per_scan_latency_ms.median`): so a metric
added to those files later (a new metrics section, say) is compared without a change here.
Left out are the inputs rather than the outcomes of a run (`parameters`, the ATE alignment's
transform, the RPE stretch, the playback rate) and what is not a number (notes, the CPU series).

The headline metrics (HEADLINE) are the ones the issue and the paper care about; they come first
in every output, with a unit and a direction. Other keys get a direction only where it is clear
(an error statistic of a trajectory metric is better lower); for the rest, a threshold must say
which way is better.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from slam_bench.protocol import TRAJECTORY_METRICS
from slam_bench.report.loading import RunRecord

__all__ = ["HEADLINE", "LOWER", "HIGHER", "OK_FRACTION", "MetricInfo", "info", "run_values"]

LOWER = "lower"  # lower is better
HIGHER = "higher"
OK_FRACTION = "ok_fraction"  # share of a cell's runs that finished ok: computed per cell

# Inputs of a run, not outcomes: a difference there is a configuration change, not a regression.
_SKIPPED_METRICS = ("parameters", "ate.transform", "rpe.delta", "rpe.all_pairs")
_SKIPPED_RESOURCES = ("rate", "cpu_percent")
# Leaves of a trajectory metric that are error statistics (counts such as n_used are not).
_ERROR_STATS = ("rmse", "mean", "median", "std", "max", "min")


@dataclass(frozen=True)
class MetricInfo:
    key: str
    label: str
    unit: str = ""
    direction: str | None = None  # LOWER, HIGHER, or None: no side is better by itself
    scale: float = 1.0  # shown value = stored value * scale (bytes shown as MiB)
    headline: bool = False


def _headline(key: str, label: str, unit: str, direction: str, scale: float = 1.0) -> MetricInfo:
    return MetricInfo(key, label, unit, direction, scale, headline=True)


HEADLINE: tuple[MetricInfo, ...] = tuple(
    _headline(*spec)
    for spec in (
        ("ate_rmse", "ATE RMSE", "m", LOWER),
        ("rpe.translation.rmse", "RPE translation RMSE", "m", LOWER),
        ("rpe.rotation_deg.rmse", "RPE rotation RMSE", "deg", LOWER),
        ("relations.translation_mean", "relation translation error", "m", LOWER),
        ("relations.rotation_mean_deg", "relation rotation error", "deg", LOWER),
        ("occupied_proportion", "occupied proportion", "", LOWER),  # docs/metrics.md §2: for all
        ("occupied_proportion_all_cells", "occupied proportion (all cells)", "", LOWER),
        ("corners", "corners", "", LOWER),  # three map metrics, more means lower quality
        ("enclosed_areas", "enclosed areas", "", LOWER),
        ("cpu_seconds", "CPU time", "s", LOWER),
        ("per_scan_latency_ms.median", "per-scan latency median", "ms", LOWER),
        ("per_scan_latency_ms.p95", "per-scan latency p95", "ms", LOWER),
        ("peak_rss_bytes", "peak memory", "MiB", LOWER, 1.0 / 2**20),
        ("real_time_factor", "real-time factor", "×", HIGHER),
        ("wall_time_s", "wall time", "s", LOWER),
        (OK_FRACTION, "runs ok", "", HIGHER),
    )
)
_BY_KEY = {m.key: m for m in HEADLINE}


def info(key: str) -> MetricInfo:
    """The metric's label, unit and direction (a plain entry for keys not in HEADLINE)."""
    if key in _BY_KEY:
        return _BY_KEY[key]
    parts = key.split(".")
    in_trajectory_metric = any(p in TRAJECTORY_METRICS for p in parts[:-1])
    leaf = parts[-1]
    is_error = in_trajectory_metric and (
        leaf in _ERROR_STATS
        or leaf.endswith(tuple(f"_{s}" for s in _ERROR_STATS))
        or leaf.endswith("_deg")
    )
    return MetricInfo(key, key, direction=LOWER if is_error else None)


def run_values(run: RunRecord) -> dict[str, float]:
    """Every compared number of one run, by dotted key (metrics.json first, then resources)."""
    out: dict[str, float] = {}
    _flatten(run.metrics, "", _SKIPPED_METRICS, out)
    resources: dict[str, float] = {}
    _flatten(run.resources, "", _SKIPPED_RESOURCES, resources)
    for key, value in resources.items():
        out.setdefault(key, value)  # a metric of the same name wins (none today)
    return out


def _flatten(obj: Any, prefix: str, skipped: tuple[str, ...], out: dict[str, float]) -> None:
    if not isinstance(obj, dict):
        return
    for name, value in obj.items():
        key = f"{prefix}{name}"
        if key in skipped:
            continue
        if isinstance(value, dict):
            _flatten(value, f"{key}.", skipped, out)
        elif (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        ):
            out[key] = float(value)
