"""Relation-based error (Kümmerle et al. 2009, "On measuring the accuracy of SLAM algorithms").

Each relation says where the robot was at t2 in the frame of its pose at t1 (a locally
verified ground truth), so the metric needs no global frame and no alignment. For each
relation the estimate is interpolated at t1 and t2, the estimated relation
δ = P(t1)⁻¹ ⊕ P(t2) is compared with the given one δ*, and the error relation
e = δ*⁻¹ ⊕ δ gives a translational error |trans(e)| (m) and a rotational error |yaw(e)| (rad).

Kümmerle et al. define the metric as the mean of the squared errors, but their tables report
the mean ± standard deviation of the *absolute* errors (m, deg), so we report both: the
absolute means and stds (metres, radians and degrees) and the squared means and stds
(m², rad²). A relation whose endpoint is outside the estimate's span (or in a gap longer than
max_gap_s) cannot be evaluated; it is counted in n_outside, never silently dropped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from slam_bench.core.geometry import relative, wrap_angle
from slam_bench.core.types import Relation, Trajectory
from slam_bench.errors import InputError
from slam_bench.metrics.trajectory.association import DEFAULT_MAX_GAP_S, interpolate


@dataclass(frozen=True)
class RelationsResult:
    n_used: int
    n_outside: int
    translation_errors: np.ndarray  # (n_used,) metres
    rotation_errors: np.ndarray  # (n_used,) radians, absolute, wrapped
    used: np.ndarray  # (n_relations,) bool: which relations were evaluated

    @property
    def translation_mean(self) -> float:
        return float(np.mean(self.translation_errors))

    @property
    def translation_std(self) -> float:
        return float(np.std(self.translation_errors))

    @property
    def rotation_mean(self) -> float:
        return float(np.mean(self.rotation_errors))

    @property
    def rotation_std(self) -> float:
        return float(np.std(self.rotation_errors))

    def as_dict(self) -> dict:
        """The metrics.json "relations" entry (absolute errors first, as the layout names)."""
        t, r = self.translation_errors, self.rotation_errors
        return {
            "translation_mean": self.translation_mean,
            "translation_std": self.translation_std,
            "rotation_mean": self.rotation_mean,
            "rotation_std": self.rotation_std,
            "rotation_mean_deg": float(np.degrees(self.rotation_mean)),
            "rotation_std_deg": float(np.degrees(self.rotation_std)),
            "translation_max": float(np.max(t)),
            "rotation_max": float(np.max(r)),
            "translation_sq_mean": float(np.mean(t * t)),
            "translation_sq_std": float(np.std(t * t)),
            "rotation_sq_mean": float(np.mean(r * r)),
            "rotation_sq_std": float(np.std(r * r)),
            "n_used": self.n_used,
            "n_outside": self.n_outside,
            "units": "translation m (sq: m^2), rotation rad (sq: rad^2), *_deg degrees",
        }


def relation_errors(
    estimate: Trajectory, relations: Sequence[Relation], max_gap_s: float = DEFAULT_MAX_GAP_S
) -> RelationsResult:
    """Errors of `estimate` on `relations`; raises InputError if none can be evaluated."""
    if len(relations) == 0:
        raise InputError("relations: the relation list is empty")
    t1 = np.array([r.t1 for r in relations], dtype=np.float64)
    t2 = np.array([r.t2 for r in relations], dtype=np.float64)
    given = np.array([[r.x, r.y, r.yaw] for r in relations], dtype=np.float64)
    p1, ok1 = interpolate(estimate, t1, max_gap_s)
    p2, ok2 = interpolate(estimate, t2, max_gap_s)
    used = ok1 & ok2
    n_used = int(np.count_nonzero(used))
    if n_used == 0:
        raise InputError(
            f"relations: none of the {len(relations)} relations has both endpoints within the "
            f"estimate's time span (max_gap_s={max_gap_s})"
        )
    estimated = relative(p1[used], p2[used])
    err = relative(given[used], estimated)
    return RelationsResult(
        n_used=n_used,
        n_outside=int(len(relations) - n_used),
        translation_errors=np.linalg.norm(err[:, :2], axis=1),
        rotation_errors=np.abs(wrap_angle(err[:, 2])),
        used=used,
    )
