"""Trajectory metrics on plain arrays: ATE, RPE and the Kümmerle relation error.

All three first associate the estimate with the reference stamps by interpolation
(association.py); only ATE needs a global alignment (alignment.py).
"""

from slam_bench.metrics.trajectory.alignment import ALIGNMENTS, align, fit_se2
from slam_bench.metrics.trajectory.association import (
    DEFAULT_MAX_GAP_S,
    Association,
    associate,
    interpolate,
)
from slam_bench.metrics.trajectory.ate import AteResult, ate
from slam_bench.metrics.trajectory.relations import RelationsResult, relation_errors
from slam_bench.metrics.trajectory.rpe import DELTA_UNITS, RpeResult, rpe
from slam_bench.metrics.trajectory.stats import ErrorStats, error_stats

__all__ = [
    "ALIGNMENTS",
    "DEFAULT_MAX_GAP_S",
    "DELTA_UNITS",
    "Association",
    "AteResult",
    "ErrorStats",
    "RelationsResult",
    "RpeResult",
    "align",
    "associate",
    "ate",
    "error_stats",
    "fit_se2",
    "interpolate",
    "relation_errors",
    "rpe",
]
