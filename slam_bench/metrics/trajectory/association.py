"""Time association: the estimate interpolated at the reference stamps.

Interpolation, not nearest neighbour, so that an estimate published at a different rate than
the reference is not penalised by the stamp offset. Position is linear, yaw follows the shorter
arc (so +179° → -179° passes through 180°, not through 0°). A stamp outside the estimate's
span, or between two estimate poses further apart than `max_gap_s`, is left unmatched rather
than extrapolated: inventing poses over a gap would hide exactly the failures we measure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.geometry import wrap_angle
from slam_bench.core.types import Trajectory

DEFAULT_MAX_GAP_S = 0.5
# A query this close to an estimate stamp takes that pose as is (TUM writes 6 decimals, so
# the "same" stamp read from two files can differ by float rounding).
SNAP_TOL_S = 1e-6


def interpolate(
    estimate: Trajectory, stamps: np.ndarray, max_gap_s: float = DEFAULT_MAX_GAP_S
) -> tuple[np.ndarray, np.ndarray]:
    """Poses (n, 3) of `estimate` at `stamps` and a mask of the stamps that could be matched.

    Unmatched rows hold NaN. `estimate` may be in any order (it is sorted here).
    """
    if max_gap_s < 0:
        raise ValueError(f"max_gap_s must be >= 0, got {max_gap_s}")
    est = estimate.sorted_by_time()
    t = np.asarray(stamps, dtype=np.float64).reshape(-1)
    out = np.full((len(t), 3), np.nan)
    if len(est) == 0 or len(t) == 0:
        return out, np.zeros(len(t), dtype=bool)
    s = est.stamps
    poses = np.column_stack([est.xy, est.yaw])

    # Snap to an estimate pose within SNAP_TOL_S (nearest of the two neighbours).
    hi = np.clip(np.searchsorted(s, t, side="left"), 0, len(s) - 1)
    lo = np.clip(hi - 1, 0, len(s) - 1)
    near = np.where(np.abs(s[hi] - t) <= np.abs(s[lo] - t), hi, lo)
    snapped = np.abs(s[near] - t) <= SNAP_TOL_S
    out[snapped] = poses[near[snapped]]

    # Interpolate strictly inside a bracket [s[i-1], s[i]] no longer than max_gap_s.
    i = np.searchsorted(s, t, side="right")
    inside = (i > 0) & (i < len(s)) & ~snapped
    i0 = np.clip(i - 1, 0, len(s) - 1)
    i1 = np.clip(i, 0, len(s) - 1)
    gap = s[i1] - s[i0]
    inside &= gap <= max_gap_s
    inside &= gap > 0
    if np.any(inside):
        a = (t[inside] - s[i0[inside]]) / gap[inside]
        p0, p1 = poses[i0[inside]], poses[i1[inside]]
        xy = p0[:, :2] + a[:, None] * (p1[:, :2] - p0[:, :2])
        yaw = wrap_angle(p0[:, 2] + a * wrap_angle(p1[:, 2] - p0[:, 2]))
        out[inside] = np.column_stack([xy, yaw])
    return out, snapped | inside


@dataclass(frozen=True)
class Association:
    """Reference poses and the estimate at the same stamps, reference time order."""

    stamps: np.ndarray  # (m,) matched reference stamps
    reference: np.ndarray  # (m, 3)
    estimate: np.ndarray  # (m, 3) interpolated
    n_unmatched: int  # reference stamps with no estimate pose

    @property
    def n_matched(self) -> int:
        return int(len(self.stamps))


def associate(
    estimate: Trajectory, reference: Trajectory, max_gap_s: float = DEFAULT_MAX_GAP_S
) -> Association:
    """Match every reference pose to the estimate interpolated at its stamp."""
    ref = reference.sorted_by_time()
    est_poses, ok = interpolate(estimate, ref.stamps, max_gap_s)
    ref_poses = np.column_stack([ref.xy, ref.yaw])
    return Association(
        stamps=ref.stamps[ok],
        reference=ref_poses[ok],
        estimate=est_poses[ok],
        n_unmatched=int(np.count_nonzero(~ok)),
    )
