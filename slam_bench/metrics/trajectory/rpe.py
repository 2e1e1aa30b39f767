"""Relative pose error (RPE): drift over a fixed stretch, independent of the global frame.

For each pair of matched reference poses (i, j) a `delta` apart, the error is
E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j), with Q the reference and P the estimate (Sturm et al. 2012);
we report |translation(E)| in metres and |yaw(E)| in radians. The delta is counted either in
frames (matched reference poses) or in metres travelled along the reference, which makes
results comparable across sensors with different scan rates.
With all_pairs every pose starts a pair (overlapping windows); otherwise the pairs are
consecutive, non-overlapping stretches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.geometry import relative, wrap_angle
from slam_bench.core.types import Trajectory
from slam_bench.errors import InputError
from slam_bench.metrics.trajectory.association import DEFAULT_MAX_GAP_S, associate
from slam_bench.metrics.trajectory.stats import ErrorStats, error_stats

DELTA_UNITS = ("m", "frames")


@dataclass(frozen=True)
class RpeResult:
    delta: float
    delta_unit: str
    all_pairs: bool
    n_pairs: int
    n_matched: int
    n_unmatched: int
    translation: ErrorStats  # metres
    rotation: ErrorStats  # radians
    pairs: np.ndarray  # (n_pairs, 2) indices into the matched reference poses

    def as_dict(self) -> dict:
        """The metrics.json "rpe" entry."""
        return {
            "delta": self.delta,
            "delta_unit": self.delta_unit,
            "all_pairs": self.all_pairs,
            "n_pairs": self.n_pairs,
            "n_matched": self.n_matched,
            "n_unmatched": self.n_unmatched,
            "translation": self.translation.as_dict(),
            "rotation": self.rotation.as_dict(),
            "rotation_deg": {
                k: (float(np.degrees(v)) if k != "n" else v)
                for k, v in self.rotation.as_dict().items()
            },
        }


def pairs_by_frames(n: int, delta: int, all_pairs: bool) -> np.ndarray:
    """Index pairs (i, i + delta)."""
    if delta < 1:
        raise ValueError(f"RPE delta in frames must be >= 1, got {delta}")
    starts = np.arange(0, n - delta) if all_pairs else np.arange(0, n - delta, delta)
    return np.column_stack([starts, starts + delta]).astype(int).reshape(-1, 2)


def pairs_by_distance(xy: np.ndarray, delta_m: float, all_pairs: bool) -> np.ndarray:
    """Pairs (i, j): j is the first pose at least delta_m further along the reference path."""
    if delta_m <= 0:
        raise ValueError(f"RPE delta in metres must be > 0, got {delta_m}")
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    travelled = np.concatenate([[0.0], np.cumsum(steps)])
    # 1e-9 m of slack so that a path of 0.1 m steps reaches 0.3 m at its third step.
    ends = np.searchsorted(travelled, travelled + delta_m - 1e-9, side="left")
    if all_pairs:
        starts = np.flatnonzero(ends < len(xy))
        return np.column_stack([starts, ends[starts]]).astype(int).reshape(-1, 2)
    pairs = []
    i = 0
    while i < len(xy) and ends[i] < len(xy):
        pairs.append((i, int(ends[i])))
        i = int(ends[i])
    return np.asarray(pairs, dtype=int).reshape(-1, 2)


def rpe(
    estimate: Trajectory,
    reference: Trajectory,
    delta: float = 1.0,
    delta_unit: str = "m",
    all_pairs: bool = True,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
) -> RpeResult:
    """RPE of `estimate` against `reference`; raises InputError when no pair fits."""
    if delta_unit not in DELTA_UNITS:
        raise ValueError(f"unknown RPE delta unit {delta_unit!r}: expected one of {DELTA_UNITS}")
    assoc = associate(estimate, reference, max_gap_s)
    if delta_unit == "frames":
        if float(delta) != int(delta):
            raise ValueError(f"RPE delta in frames must be an integer, got {delta}")
        pairs = pairs_by_frames(assoc.n_matched, int(delta), all_pairs)
    else:
        pairs = pairs_by_distance(assoc.reference[:, :2], float(delta), all_pairs)
    if len(pairs) == 0:
        raise InputError(
            f"RPE: no pose pair {delta} {delta_unit} apart among the {assoc.n_matched} matched "
            f"poses (of {len(reference)} reference poses; max_gap_s={max_gap_s})"
        )
    i, j = pairs[:, 0], pairs[:, 1]
    ref_rel = relative(assoc.reference[i], assoc.reference[j])
    est_rel = relative(assoc.estimate[i], assoc.estimate[j])
    err = relative(ref_rel, est_rel)
    return RpeResult(
        delta=float(delta),
        delta_unit=delta_unit,
        all_pairs=all_pairs,
        n_pairs=int(len(pairs)),
        n_matched=assoc.n_matched,
        n_unmatched=assoc.n_unmatched,
        translation=error_stats(np.linalg.norm(err[:, :2], axis=1)),
        rotation=error_stats(np.abs(wrap_angle(err[:, 2]))),
        pairs=pairs,
    )
