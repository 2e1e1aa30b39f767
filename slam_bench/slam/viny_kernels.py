"""Numba kernels of vinySLAM (Huletski, Kartashov, Krinkin 2017): the map cell as a belief of
the transferable belief model (TBM), its combination rule, the scan-to-map cost and the
Monte-Carlo pose search, written from the paper and the OSLL slam-constructor's documented
behaviour (no code taken from it).

A cell's belief has masses on {occupied} (o), {empty} (e), {occupied, empty} = unknown (u)
and the empty set = conflict. Combination leaves no conflict (see `combine`), so a cell is
stored as (o, e) in a float32 (h, w, 2) array and u = 1 - o - e; a cell never observed is
(0, 0), i.e. u = 1 (vacuous belief).

Cell coordinates are continuous: (world - origin) / resolution; row = y, column = x.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.slam.grid_walk import walk_start

OCC, EMP = 0, 1  # index of the occupied and empty masses in the last axis of the grid


@njit(cache=True, inline="always")
def observation(prob_occ: float, quality: float) -> tuple[float, float]:
    """The belief of one observation with occupancy probability `prob_occ` and quality
    `quality` (estimator quality x scan quality): what quality does not commit stays unknown.
    Returns (o, e); u = 1 - quality."""
    return prob_occ * quality, (1.0 - prob_occ) * quality


@njit(cache=True, inline="always")
def combine(o: float, e: float, oo: float, oe: float) -> tuple[float, float]:
    """Conjunctive combination of the cell belief (o, e, u) with an observation (oo, oe, ou),
    then the conflict mass (o meets oe, e meets oo) dropped and the rest renormalised: i.e.
    Dempster's rule. A total conflict (an absolutely sure cell contradicted by an absolutely
    sure observation) resets the cell to unknown, as the original's normalisation does."""
    u = 1.0 - o - e
    ou = 1.0 - oo - oe
    no = o * (oo + ou) + u * oo
    ne = e * (oe + ou) + u * oe
    nu = u * ou
    k = no + ne + nu  # = 1 - conflict
    if k <= 0.0:
        return 0.0, 0.0
    return no / k, ne / k


@njit(cache=True, inline="always")
def discrepancy(o: float, e: float, oo: float, oe: float) -> float:
    """How much an observation (oo, oe) disagrees with a cell (o, e), in [0, 1]: the unknown
    masses of both count half (half of them averaged), the known part is the mean of the
    conflict of the conjunctive combination and the difference of the occupied masses.
    0 = a sure obstacle observed where the map is surely occupied, 1 = where it is surely
    empty, 0.5 = an unknown cell."""
    u = 1.0 - o - e
    ou = 1.0 - oo - oe
    conflict = o * oe + e * oo
    unknown = 0.5 * (u + ou)
    return 0.5 * unknown + (1.0 - unknown) * 0.5 * (conflict + abs(oo - o))


@njit(cache=True, inline="always")
def _impact(grid: np.ndarray, i: int, j: int) -> float:
    """1 - discrepancy of a sure obstacle observed in cell (column i, row j); 0.5 off the
    grid (an unknown cell: the original's map is unbounded)."""
    if 0 <= i < grid.shape[1] and 0 <= j < grid.shape[0]:
        return 1.0 - discrepancy(grid[j, i, OCC], grid[j, i, EMP], 1.0, 0.0)
    return 0.5


@njit(cache=True)
def scan_probability(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    weights: np.ndarray,
    x: float,
    y: float,
    th: float,
    bilinear: bool,
) -> float:
    """The method's scan-to-map score: the weighted mean over the scan's hits of
    1 - discrepancy(cell under the hit, a sure obstacle). Higher = better. A hit off the
    grid lands on an unknown cell (the original's map is unbounded): 0.5. `hits` in metres
    in the laser frame, (x, y, th) the laser pose."""
    c = math.cos(th)
    s = math.sin(th)
    # with `bilinear`, the score is interpolated between the four nearest cell centres
    shift = 0.5 if bilinear else 0.0
    u0 = (x - ox) * inv_res - shift
    v0 = (y - oy) * inv_res - shift
    total = 0.0
    wsum = 0.0
    for k in range(hits.shape[0]):
        u = u0 + (c * hits[k, 0] - s * hits[k, 1]) * inv_res
        v = v0 + (s * hits[k, 0] + c * hits[k, 1]) * inv_res
        i = int(math.floor(u))
        j = int(math.floor(v))
        if bilinear:
            fu = u - i
            fv = v - j
            a = (1.0 - fu) * _impact(grid, i, j) + fu * _impact(grid, i + 1, j)
            b = (1.0 - fu) * _impact(grid, i, j + 1) + fu * _impact(grid, i + 1, j + 1)
            p = a + fv * (b - a)
        else:
            p = _impact(grid, i, j)
        total += weights[k] * p
        wsum += weights[k]
    if wsum <= 0.0:
        return 0.5
    return total / wsum


@njit(cache=True)
def monte_carlo_search(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    weights: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    sigma_xy: float,
    sigma_theta: float,
    noise: np.ndarray,
    failed_limit: int,
    bilinear: bool,
) -> tuple[float, float, float, float, int, bool]:
    """The Monte-Carlo scan matcher of tinySLAM in slam-constructor's form: Gaussian samples
    around the best pose so far (standard normals in `noise` (n, 3), so the caller owns the
    seed), a sample that scores strictly better becomes the best; the search ends after
    `failed_limit` failed samples since the last shrink or len(noise) samples in all; an
    improvement found only after more than failed_limit // 3 failures halves both sigmas and
    restarts the failure count (the search has closed in on a peak).
    Returns (x, y, theta, best score, samples tried, improved)."""
    bx, by, bth = x0, y0, th0
    best = scan_probability(grid, inv_res, ox, oy, hits, weights, bx, by, bth, bilinear)
    sxy = sigma_xy
    sth = sigma_theta
    failed = 0
    tried = 0
    improved = False
    shrink_after = failed_limit // 3
    while failed < failed_limit and tried < noise.shape[0]:
        cx = bx + sxy * noise[tried, 0]
        cy = by + sxy * noise[tried, 1]
        cth = bth + sth * noise[tried, 2]
        tried += 1
        p = scan_probability(grid, inv_res, ox, oy, hits, weights, cx, cy, cth, bilinear)
        if p > best:
            best = p
            bx, by, bth = cx, cy, cth
            improved = True
            if failed > shrink_after:
                sxy *= 0.5
                sth *= 0.5
                failed = 0
        else:
            failed += 1
    return bx, by, bth, best, tried, improved


@njit(cache=True)
def update_map(
    grid: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    lx: float,
    ly: float,
    lth: float,
    ends: np.ndarray,
    is_hit: np.ndarray,
    occ_prob: float,
    occ_qual: float,
    empty_prob: float,
    empty_qual: float,
    scan_quality: float,
    blur: float,
) -> None:
    """Integrate one scan from laser pose (lx, ly, lth), ray by ray in scan order, every cell
    a ray crosses combined once per ray (as the original: a cell crossed by many rays of a
    scan gets many weak empty observations). The end cell of a hit gets the occupied
    observation (occ_prob, occ_qual x scan_quality); every other cell the empty one
    (empty_prob, empty_qual x scan_quality), except within `blur` metres before the hit
    (rays longer than `blur`), where the occupancy rises towards the hit:
    occ_prob x (1 - d^2 / blur^2) at distance d, still with the empty quality (the paper's
    wall blurring, which widens the cost's basin around walls). No-return rays clear to
    their end. `ends` (n, 2) in metres in the laser frame."""
    h, w = grid.shape[0], grid.shape[1]
    c = math.cos(lth)
    s = math.sin(lth)
    x0 = (lx - ox) * inv_res
    y0 = (ly - oy) * inv_res
    res = 1.0 / inv_res
    blur_sq = blur * blur
    eo, ee = observation(empty_prob, empty_qual * scan_quality)
    ho, he = observation(occ_prob, occ_qual * scan_quality)
    bq = empty_qual * scan_quality
    for k in range(ends.shape[0]):
        wx = c * ends[k, 0] - s * ends[k, 1]
        wy = s * ends[k, 0] + c * ends[k, 1]
        x1 = x0 + wx * inv_res
        y1 = y0 + wy * inv_res
        length_sq = wx * wx + wy * wy
        blurred = is_hit[k] and blur_sq > 0.0 and blur_sq < length_sq
        dx = x1 - x0
        dy = y1 - y0
        (ix, iy, ex, ey, step_x, step_y, tdx, tdy, tmx, tmy, n_steps) = walk_start(
            x0, y0, x1, y1, dx, dy
        )
        for _ in range(n_steps + 1):
            at_end = ix == ex and iy == ey
            if 0 <= ix < w and 0 <= iy < h:
                if at_end and is_hit[k]:
                    oo, oe = ho, he
                elif blurred:
                    # distance from the cell centre to the hit, metres
                    ddx = (ix + 0.5 - x1) * res
                    ddy = (iy + 0.5 - y1) * res
                    d_sq = ddx * ddx + ddy * ddy
                    if d_sq < blur_sq:
                        oo, oe = observation(occ_prob * (1.0 - d_sq / blur_sq), bq)
                    else:
                        oo, oe = eo, ee
                else:
                    oo, oe = eo, ee
                no, ne = combine(float(grid[iy, ix, OCC]), float(grid[iy, ix, EMP]), oo, oe)
                grid[iy, ix, OCC] = no
                grid[iy, ix, EMP] = ne
            if at_end:
                break
            if tmx < tmy:
                ix += step_x
                tmx += tdx
            else:
                iy += step_y
                tmy += tdy


@njit(cache=True)
def to_percent(grid: np.ndarray) -> np.ndarray:
    """int8 ROS occupancy: -1 where the cell was never observed (all mass unknown), else
    round(100 * o / (o + e)), the original's "TBM-consistent" conversion: the probability of
    occupied among what is known, the unknown mass left out."""
    h, w = grid.shape[0], grid.shape[1]
    out = np.empty((h, w), dtype=np.int8)
    for i in range(h):
        for j in range(w):
            o = float(grid[i, j, OCC])
            known = o + float(grid[i, j, EMP])
            if known <= 0.0:
                out[i, j] = -1
            else:
                out[i, j] = np.int8(int(math.floor(100.0 * o / known + 0.5)))
    return out
