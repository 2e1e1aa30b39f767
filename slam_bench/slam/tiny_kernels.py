"""Numba kernels of tinySLAM (Steux & El Hamzaoui, "tinySLAM: a SLAM algorithm in less than
200 lines C-language program", ICARCV 2010), written from the paper's description.

The map holds one uint16 per cell: 0 = surely an obstacle, NO_OBSTACLE = surely free.
Cell coordinates are continuous: (world - origin) / resolution.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.slam.grid_walk import walk_start

OBSTACLE = 0
NO_OBSTACLE = 65500  # the original's TS_NO_OBSTACLE (headroom below 65535)
UNKNOWN = 32768


@njit(cache=True, fastmath=True)
def scan_distance(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    x: float,
    y: float,
    th: float,
    bilinear: bool,
) -> float:
    """The paper's distance of a scan to the map: the mean map value at the transformed hit
    points (lower = the scan lies on obstacles). With `bilinear`, the value is interpolated
    between the four nearest cell centres instead of read from the one cell: at 5 cm cells
    the nearest-cell score is flat over a cell, which leaves the hill climbing a +-2.5 cm
    plateau to wander on (the original's 1 cm cells did not have that problem).
    `hits` are in cells (metres * inv_res). Points off the grid are skipped; a scan with no
    point on the grid scores the worst value."""
    h, w = grid.shape
    c = math.cos(th)
    s = math.sin(th)
    # cell coordinates of the pose; bilinear samples sit at cell centres (hence -0.5)
    shift = 0.5 if bilinear else 0.0
    u0 = (x - ox) * inv_res - shift
    v0 = (y - oy) * inv_res - shift
    total = 0.0
    count = 0
    for k in range(hits.shape[0]):
        u = u0 + c * hits[k, 0] - s * hits[k, 1]
        v = v0 + s * hits[k, 0] + c * hits[k, 1]
        if u < 0.0 or v < 0.0:
            continue
        i0 = int(u)
        j0 = int(v)
        if bilinear:
            if i0 + 1 < w and j0 + 1 < h:
                fu = u - i0
                fv = v - j0
                a = (1.0 - fu) * grid[j0, i0] + fu * grid[j0, i0 + 1]
                b = (1.0 - fu) * grid[j0 + 1, i0] + fu * grid[j0 + 1, i0 + 1]
                total += a + fv * (b - a)
                count += 1
        elif i0 < w and j0 < h:
            total += grid[j0, i0]
            count += 1
    if count == 0:
        return float(NO_OBSTACLE)
    return total / count


@njit(cache=True)
def monte_carlo_search(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    sigma_xy: float,
    sigma_theta: float,
    noise: np.ndarray,
    failures_to_halve: int,
    bilinear: bool,
    min_sigma_xy: float,
    max_dxy: float = math.inf,
    max_dth: float = math.inf,
) -> tuple[float, float, float, float, int]:
    """Random-mutation hill climbing: mutate the best pose so far with Gaussian noise
    (standard normals given in `noise` (n, 3), so the caller owns the seed), keep a mutation
    that lowers the distance, halve both sigmas after `failures_to_halve` failed mutations
    in a row. Runs at most len(noise) mutations, and stops once sigma_xy < min_sigma_xy
    (further steps are far below a cell). A mutation further than max_dxy (in x or y) or
    max_dth from (x0, y0, th0) counts as failed: the search stays in the region the prior's
    error can span. `hits` in metres.
    Returns (x, y, theta, best distance, mutations tried)."""
    cell_hits = hits * inv_res
    bx, by, bth = x0, y0, th0
    best = scan_distance(grid, inv_res, ox, oy, cell_hits, bx, by, bth, bilinear)
    sxy = sigma_xy
    sth = sigma_theta
    failures = 0
    tried = 0
    for k in range(noise.shape[0]):
        if sxy < min_sigma_xy:
            break
        tried += 1
        cx = bx + sxy * noise[k, 0]
        cy = by + sxy * noise[k, 1]
        cth = bth + sth * noise[k, 2]
        if abs(cx - x0) > max_dxy or abs(cy - y0) > max_dxy or abs(cth - th0) > max_dth:
            d = math.inf
        else:
            d = scan_distance(grid, inv_res, ox, oy, cell_hits, cx, cy, cth, bilinear)
        if d < best:
            best = d
            bx, by, bth = cx, cy, cth
            failures = 0
        else:
            failures += 1
            if failures >= failures_to_halve:
                sxy *= 0.5
                sth *= 0.5
                failures = 0
    return bx, by, bth, best, tried


@njit(cache=True)
def _blend(
    grid: np.ndarray, touched: np.ndarray, ix: int, iy: int, value: float, quality: int
) -> None:
    v = int(value)
    grid[iy, ix] = ((256 - quality) * int(grid[iy, ix]) + quality * v) >> 8
    touched[iy, ix] = True


@njit(cache=True)
def update_map(
    grid: np.ndarray,
    touched: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    lx: float,
    ly: float,
    lth: float,
    ends: np.ndarray,
    ranges: np.ndarray,
    is_hit: np.ndarray,
    hole_width: float,
    quality: int,
) -> None:
    """Integrate one scan from laser pose (lx, ly, lth): every ray is walked from the laser
    to half a hole width beyond its hit, and each cell is blended towards the profile value
    with weight quality/256. The profile is free until hole_width/2 before the hit, falls
    linearly to OBSTACLE at the hit and rises linearly back to free hole_width/2 after it
    (the paper's "hole" that gives the distance function a wide, smooth basin). Rays with
    no hit (is_hit False) write free all along, to their end."""
    h, w = grid.shape
    c = math.cos(lth)
    s = math.sin(lth)
    half = 0.5 * hole_width
    x0 = (lx - ox) * inv_res
    y0 = (ly - oy) * inv_res
    res = 1.0 / inv_res
    for k in range(ends.shape[0]):
        r = ranges[k]
        ux = c * ends[k, 0] / r - s * ends[k, 1] / r
        uy = s * ends[k, 0] / r + c * ends[k, 1] / r
        length = r + half if is_hit[k] else r
        x1 = x0 + ux * length * inv_res
        y1 = y0 + uy * length * inv_res
        (ix, iy, ex, ey, step_x, step_y, tdx, tdy, tmx, tmy, n_steps) = walk_start(
            x0, y0, x1, y1, ux, uy
        )
        for _ in range(n_steps + 1):
            if 0 <= ix < w and 0 <= iy < h:
                if is_hit[k]:
                    # distance of the cell centre along the ray, in metres
                    d = ((ix + 0.5 - x0) * ux + (iy + 0.5 - y0) * uy) * res
                    off = abs(d - r)
                    if off >= half:
                        value = float(NO_OBSTACLE)
                    else:
                        value = OBSTACLE + (NO_OBSTACLE - OBSTACLE) * off / half
                else:
                    value = float(NO_OBSTACLE)
                _blend(grid, touched, ix, iy, value, quality)
            if ix == ex and iy == ey:
                break
            if tmx < tmy:
                ix += step_x
                tmx += tdx
            else:
                iy += step_y
                tmy += tdy


@njit(cache=True)
def to_percent(grid: np.ndarray, touched: np.ndarray) -> np.ndarray:
    """int8 ROS occupancy: -1 where never touched, else round(100 * (1 - value/NO_OBSTACLE))."""
    h, w = grid.shape
    out = np.empty((h, w), dtype=np.int8)
    for i in range(h):
        for j in range(w):
            if not touched[i, j]:
                out[i, j] = -1
            else:
                p = 1.0 - min(float(grid[i, j]), float(NO_OBSTACLE)) / NO_OBSTACLE
                out[i, j] = np.int8(int(math.floor(100.0 * p + 0.5)))
    return out


@njit(cache=True)
def sweep_search(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    dxy: np.ndarray,
    dth: np.ndarray,
    bilinear: bool,
) -> tuple[float, float, float, float]:
    """Exhaustive search of the distance over the prior (x0, y0, th0) plus every combination
    of offsets dxy (in x and in y) and dth: where the window the odometry error spans is wider
    than the hill climbing reliably reaches, this finds the basin to start it in. The prior
    is always a candidate, so the result never scores worse than it. `hits` in metres.
    Returns (x, y, theta, best distance)."""
    cell_hits = hits * inv_res
    bx, by, bth = x0, y0, th0
    best = scan_distance(grid, inv_res, ox, oy, cell_hits, x0, y0, th0, bilinear)
    for t in range(dth.shape[0]):
        cth = th0 + dth[t]
        for i in range(dxy.shape[0]):
            for j in range(dxy.shape[0]):
                cx = x0 + dxy[i]
                cy = y0 + dxy[j]
                d = scan_distance(grid, inv_res, ox, oy, cell_hits, cx, cy, cth, bilinear)
                if d < best:
                    best = d
                    bx, by, bth = cx, cy, cth
    return bx, by, bth, best
