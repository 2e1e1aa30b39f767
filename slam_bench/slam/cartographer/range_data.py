"""One scan as cartographer's local SLAM consumes it: returns and misses, voxel-filtered.

Follows trajectory_builder_2d: returns within [min_range, max_range] are hits, beams with no
return (or beyond max_range) become misses of `missing_data_ray_length` (they clear free space
but mark nothing), both thinned by a voxel filter. The scan matchers see fewer points: an
adaptive voxel filter picks the largest voxel (up to max_length) that still leaves
min_num_points, so matching cost is bounded whatever the beam count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from slam_bench.core.geometry import transform_points
from slam_bench.core.types import LaserScan
from slam_bench.slam.scan_points import split_beams


@dataclass(frozen=True)
class RangeData:
    """Laser-frame returns (n, 2) and miss ends (m, 2), both voxel-filtered."""

    returns: np.ndarray
    misses: np.ndarray


def voxel_filter(points: np.ndarray, size: float) -> np.ndarray:
    """One point per square voxel of edge `size` (the first in scan order, which keeps the
    beam order the ray caster likes)."""
    if len(points) == 0 or size <= 0.0:
        return points
    first = _first_in_each_voxel(np.ascontiguousarray(points, dtype=np.float64), size)
    if len(first) == 0:  # voxels x points beyond an int64 (e.g. 1e15 voxels x 4,000 points)
        _, first = np.unique(np.floor(points / size).astype(np.int64), axis=0, return_index=True)
        first.sort()
    return points[first]


@njit(cache=True, nogil=True)
def _first_in_each_voxel(points: np.ndarray, size: float) -> np.ndarray:  # pragma: no cover
    """Indices, ascending, of the first point in each voxel (none when the keys would not fit
    in an int64; there is always a point otherwise). In numba, since the adaptive
    filter calls this ~10 times per scan: np.unique on the voxel rows (axis=0) cost 0.6 ms a
    call on a 1,040-beam scan, half of cartographer_slam's time per scan (cProfile)."""
    n = points.shape[0]
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx[i] = np.int64(np.floor(points[i, 0] / size))
        cy[i] = np.int64(np.floor(points[i, 1] / size))
    cx -= cx.min()
    cy -= cy.min()
    if (cx.max() + 1.0) * (cy.max() + 1.0) * n >= 2.0**62:
        return np.empty(0, dtype=np.int64)  # no room for the keys below: the caller falls back
    # voxel (row-major index into the bounding box, exact) and point index in one int64, so
    # one plain sort orders by voxel and, within a voxel, by scan order
    keyed = (cx * (cy.max() + 1) + cy) * n + np.arange(n)
    keyed.sort()
    keep = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        if j == 0 or keyed[j] // n != keyed[j - 1] // n:
            keep[keyed[j] % n] = True
    return np.flatnonzero(keep)


def adaptive_voxel_filter(
    points: np.ndarray, max_length: float, min_num_points: int, max_range: float
) -> np.ndarray:
    """Cartographer's AdaptiveVoxelFilter: the coarsest voxel edge <= max_length that keeps at
    least min_num_points (binary search until the bounds are within 10 %)."""
    pts = points[np.hypot(points[:, 0], points[:, 1]) <= max_range] if len(points) else points
    if len(pts) <= min_num_points:
        return pts
    result = voxel_filter(pts, max_length)
    if len(result) >= min_num_points:
        return result
    high, low = max_length, max_length / 2.0
    while True:
        result = voxel_filter(pts, low)
        if len(result) >= min_num_points or low < 1e-3:
            break
        high, low = low, low / 2.0
    # result(low) has enough points, result(high) too few: bisect towards the coarsest.
    while high / low > 1.1:
        mid = 0.5 * (low + high)
        candidate = voxel_filter(pts, mid)
        if len(candidate) >= min_num_points:
            low, result = mid, candidate
        else:
            high = mid
    return result


def range_data_from_scan(
    scan: LaserScan,
    min_range: float,
    max_range: float,
    missing_data_ray_length: float,
    voxel_size: float,
) -> RangeData:
    beams = split_beams(scan, min_range, max_range)
    misses = beams.no_return_dirs * missing_data_ray_length
    return RangeData(
        returns=voxel_filter(beams.hits, voxel_size), misses=voxel_filter(misses, voxel_size)
    )


def to_frame(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (n, 2) given in frame `pose` (x, y, yaw), expressed in the parent frame."""
    return transform_points(pose, points)
