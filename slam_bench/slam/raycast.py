"""Numba kernels for casting laser rays into grids.

Coordinates given to the kernels are continuous *cell* coordinates: (world - origin) / res,
so cell (i, j) covers [j, j+1) x [i, i+1) (row i = y, column j = x, ROS order). The traversal
is the exact grid walk of Amanatides & Woo (1987): every cell the segment crosses is visited
once, in order, which a plain Bresenham line only approximates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.slam.grid_walk import walk_start


@njit(cache=True)
def _walk_free(
    logodds: np.ndarray,
    last_scan: np.ndarray,
    scan_id: int,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    include_end: bool,
    l_free: float,
    l_min: float,
) -> None:
    """Add `l_free` to each cell from (x0, y0) towards (x1, y1), once per scan per cell."""
    h, w = logodds.shape
    dx = x1 - x0
    dy = y1 - y0
    (ix, iy, ex, ey, step_x, step_y, t_delta_x, t_delta_y, t_max_x, t_max_y, n_steps) = walk_start(
        x0, y0, x1, y1, dx, dy
    )
    for _ in range(n_steps + 1):
        at_end = ix == ex and iy == ey
        if at_end and not include_end:
            break
        if 0 <= ix < w and 0 <= iy < h and last_scan[iy, ix] != scan_id:
            v = logodds[iy, ix] + l_free
            logodds[iy, ix] = v if v > l_min else l_min
            last_scan[iy, ix] = scan_id
        if at_end:
            break
        if t_max_x < t_max_y:
            ix += step_x
            t_max_x += t_delta_x
        else:
            iy += step_y
            t_max_y += t_delta_y


@njit(cache=True)
def integrate_logodds(
    logodds: np.ndarray,
    last_scan: np.ndarray,
    scan_id: int,
    ox: float,
    oy: float,
    end_x: np.ndarray,
    end_y: np.ndarray,
    is_hit: np.ndarray,
    l_occ: float,
    l_free: float,
    l_min: float,
    l_max: float,
) -> None:
    """One scan into a log-odds grid: hits first (so an occupied cell is never also cleared
    by a neighbouring ray of the same scan), then the free cells of every ray.

    `last_scan[i, j]` holds the id of the last scan that touched the cell (-1 = never), so
    each cell gets at most one update per scan and "observed" is `last_scan >= 0`.
    """
    h, w = logodds.shape
    n = end_x.shape[0]
    for k in range(n):
        if not is_hit[k]:
            continue
        ix = int(math.floor(end_x[k]))
        iy = int(math.floor(end_y[k]))
        if 0 <= ix < w and 0 <= iy < h and last_scan[iy, ix] != scan_id:
            v = logodds[iy, ix] + l_occ
            logodds[iy, ix] = v if v < l_max else l_max
            last_scan[iy, ix] = scan_id
    for k in range(n):
        _walk_free(
            logodds, last_scan, scan_id, ox, oy, end_x[k], end_y[k], not is_hit[k], l_free, l_min
        )


@njit(cache=True)
def logodds_to_percent(logodds: np.ndarray, last_scan: np.ndarray) -> np.ndarray:
    """int8 ROS occupancy: -1 where never observed, else round(100 * p)."""
    h, w = logodds.shape
    out = np.empty((h, w), dtype=np.int8)
    for i in range(h):
        for j in range(w):
            if last_scan[i, j] < 0:
                out[i, j] = -1
            else:
                p = 1.0 / (1.0 + math.exp(-logodds[i, j]))
                out[i, j] = np.int8(int(math.floor(100.0 * p + 0.5)))
    return out
