"""Scan-to-submap matching as local SLAM and the constraint builder call it: an optional
correlative search for the initial guess, then the least-squares fit (matching_kernels.py)."""

from __future__ import annotations

import math

import numpy as np

from slam_bench.slam.cartographer.matching_kernels import (
    angular_step,
    correlative_search,
    least_squares_match,
)
from slam_bench.slam.cartographer.submaps import Submap


def real_time_correlative(
    submap: Submap,
    points: np.ndarray,
    pose: np.ndarray,
    linear_window: float,
    angular_window: float,
    w_t: float,
    w_r: float,
) -> tuple[np.ndarray, float]:
    """Best pose of `points` (tracking frame) in the submap near `pose`, and its score."""
    res = submap.resolution
    step = angular_step(res, float(np.max(np.hypot(points[:, 0], points[:, 1]))))
    n_ang = int(math.ceil(angular_window / step))
    n_lin = int(math.ceil(linear_window / res))
    ox, oy = submap.origin
    x, y, th, score = correlative_search(
        submap.prob,
        ox,
        oy,
        res,
        points,
        float(pose[0]),
        float(pose[1]),
        float(pose[2]),
        step,
        n_ang,
        n_lin,
        w_t,
        w_r,
    )
    return np.array([x, y, th]), float(score)


def refine(
    submap: Submap,
    points: np.ndarray,
    target_xy: np.ndarray,
    initial: np.ndarray,
    w_occ: float,
    w_t: float,
    w_r: float,
    max_iterations: int,
) -> np.ndarray:
    """CeresScanMatcher2D: the pose near `initial`, the translation pulled to `target_xy`
    and the rotation to initial's."""
    ox, oy = submap.origin
    x, y, th, _ = least_squares_match(
        submap.prob,
        ox,
        oy,
        submap.resolution,
        points,
        float(initial[0]),
        float(initial[1]),
        float(initial[2]),
        float(target_xy[0]),
        float(target_xy[1]),
        w_occ,
        w_t,
        w_r,
        int(max_iterations),
    )
    return np.array([x, y, th])
