"""Absolute trajectory error (ATE): position error after time association and alignment.

This is the paper's "trajectory RMSE" (docs/metrics.md §1.3). One pose's error is the Euclidean
distance between the aligned estimated position and the reference position; orientation is
left to RPE and the relation error, as the TUM benchmark does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.types import Trajectory
from slam_bench.errors import InputError
from slam_bench.metrics.trajectory.alignment import ALIGNMENTS, align
from slam_bench.metrics.trajectory.association import DEFAULT_MAX_GAP_S, associate
from slam_bench.metrics.trajectory.stats import ErrorStats, error_stats

# Fewer than 3 matched poses: an SE(2) fit (3 dof) would explain them exactly.
MIN_MATCHED = 3


@dataclass(frozen=True)
class AteResult:
    rmse: float
    mean: float
    median: float
    std: float
    max: float
    n_matched: int
    n_unmatched: int
    alignment: str
    transform: np.ndarray  # (x, y, yaw) applied to the estimate
    aligned: Trajectory  # estimate at the matched reference stamps, after alignment
    errors: np.ndarray  # (n_matched,) metres

    def as_dict(self) -> dict:
        """The metrics.json "ate" entry (results/layout.py)."""
        return {
            "rmse": self.rmse,
            "mean": self.mean,
            "median": self.median,
            "std": self.std,
            "max": self.max,
            "n_matched": self.n_matched,
            "n_unmatched": self.n_unmatched,
            "alignment": self.alignment,
            "transform": {
                "x": float(self.transform[0]),
                "y": float(self.transform[1]),
                "yaw": float(self.transform[2]),
            },
        }


def ate(
    estimate: Trajectory,
    reference: Trajectory,
    alignment: str = "se2",
    max_gap_s: float = DEFAULT_MAX_GAP_S,
) -> AteResult:
    """ATE of `estimate` against `reference`; raises InputError if too few poses match."""
    if alignment not in ALIGNMENTS:
        raise ValueError(f"unknown alignment {alignment!r}: expected one of {ALIGNMENTS}")
    assoc = associate(estimate, reference, max_gap_s)
    if assoc.n_matched < MIN_MATCHED:
        raise InputError(
            f"ATE: only {assoc.n_matched} of {len(reference)} reference poses fall within the "
            f"estimate's time span (need {MIN_MATCHED}; max_gap_s={max_gap_s})"
        )
    aligned, transform = align(assoc.estimate, assoc.reference, alignment)
    errors = np.linalg.norm(aligned[:, :2] - assoc.reference[:, :2], axis=1)
    st: ErrorStats = error_stats(errors)
    return AteResult(
        rmse=st.rmse,
        mean=st.mean,
        median=st.median,
        std=st.std,
        max=st.max,
        n_matched=assoc.n_matched,
        n_unmatched=assoc.n_unmatched,
        alignment=alignment,
        transform=transform,
        aligned=Trajectory(assoc.stamps, aligned[:, :2], aligned[:, 2]),
        errors=errors,
    )
