"""Numba kernels of the GMapping-family filter (Grisetti, Stachniss, Burgard 2007): the
scan-matcher's endpoint score and likelihood on a particle's shared-tile map, its hill
climbing, the improved proposal's sampling around the mode, and the ray-cast map that is
published. Written from the paper and openslam_gmapping's documented behaviour (its
ScanMatcher::score / likelihoodAndScore / optimize / likelihood), not from its code.

Maps are slam/shared_tiles.py tables: `table` (tiles_y, tiles_x) int32 into `pool`
(capacity, T, T, 3) float32 of (mean hit x, mean hit y, hits). Beams come in the base frame:
`hits` (n, 2) the end points and `frees` (n, 2) the points a little before them along the
beam, so a pose (x, y, th) of the base moves both with one rotation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.slam.grid_walk import walk_start


@njit(cache=True, inline="always")
def _tile_cell(table: np.ndarray, bits: int, cx: int, cy: int) -> int:
    """Tile index holding cell (cx, cy), or -1 (no tile, or outside the table)."""
    if cx < 0 or cy < 0:
        return -1
    ty = cy >> bits
    tx = cx >> bits
    if ty >= table.shape[0] or tx >= table.shape[1]:
        return -1
    return table[ty, tx]


@njit(cache=True)
def beam_fit(
    table: np.ndarray,
    pool: np.ndarray,
    bits: int,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    frees: np.ndarray,
    x: float,
    y: float,
    th: float,
    kernel: int,
    sigma: float,
    lsigma: float,
    free_check: bool = True,
) -> tuple[float, float, int]:
    """GMapping's per-beam fit of a pose: for each beam, among the cells within `kernel`
    cells of its end point that hold hits while the cell the same offset back along the beam
    (at the beam's free point) holds none, the one whose mean hit point is nearest; its
    squared distance d2. Returns (score = sum exp(-d2 / sigma) over fitted beams,
    log-likelihood = sum -d2 / lsigma, with -0.5 / lsigma for a beam that fits nothing,
    number of fitted beams). sigma and lsigma are in m^2 units as GMapping uses them."""
    mask = (1 << bits) - 1
    c = math.cos(th)
    s = math.sin(th)
    no_hit = -0.5 / lsigma
    score = 0.0
    lik = 0.0
    fitted = 0
    for k in range(hits.shape[0]):
        hx = x + c * hits[k, 0] - s * hits[k, 1]
        hy = y + s * hits[k, 0] + c * hits[k, 1]
        fx = x + c * frees[k, 0] - s * frees[k, 1]
        fy = y + s * frees[k, 0] + c * frees[k, 1]
        hcx = int(math.floor((hx - ox) * inv_res))
        hcy = int(math.floor((hy - oy) * inv_res))
        dfx = int(math.floor((fx - ox) * inv_res)) - hcx
        dfy = int(math.floor((fy - oy) * inv_res)) - hcy
        best = 1e30
        for yy in range(-kernel, kernel + 1):
            cy = hcy + yy
            for xx in range(-kernel, kernel + 1):
                cx = hcx + xx
                t = _tile_cell(table, bits, cx, cy)
                if t < 0:
                    continue
                j = cy & mask
                i = cx & mask
                if pool[t, j, i, 2] <= 0.0:
                    continue
                # the cell before it along the beam must be free (no hit): a wall seen
                # from the other side does not fit
                if free_check:
                    fcx = cx + dfx
                    fcy = cy + dfy
                    tf = _tile_cell(table, bits, fcx, fcy)
                    if tf >= 0 and pool[tf, fcy & mask, fcx & mask, 2] > 0.0:
                        continue
                ddx = hx - pool[t, j, i, 0]
                ddy = hy - pool[t, j, i, 1]
                d2 = ddx * ddx + ddy * ddy
                if d2 < best:
                    best = d2
        if best < 1e29:
            score += math.exp(-best / sigma)
            lik += -best / lsigma
            fitted += 1
        else:
            lik += no_hit
    return score, lik, fitted


@njit(cache=True)
def hill_climb(
    table: np.ndarray,
    pool: np.ndarray,
    bits: int,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    frees: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    kernel: int,
    sigma: float,
    lsigma: float,
    lstep: float,
    astep: float,
    iterations: int,
    max_rounds: int,
    free_check: bool = True,
) -> tuple[float, float, float, float, int]:
    """GMapping's matcher: from (x0, y0, th0) try the six moves +-lstep in x and y and
    +-astep in heading, take the best if it raises the score, else halve both steps
    (a refinement); stop when nothing improves after `iterations` refinements (or after
    max_rounds rounds, a guard). Returns (x, y, th, score, score evaluations)."""
    cx, cy, cth = x0, y0, th0
    current = beam_fit(
        table,
        pool,
        bits,
        inv_res,
        ox,
        oy,
        hits,
        frees,
        cx,
        cy,
        cth,
        kernel,
        sigma,
        lsigma,
        free_check,
    )[0]
    best = -1.0
    ld = lstep
    ad = astep
    refinement = 0
    evals = 1
    rounds = 0
    while True:
        if best >= current:
            refinement += 1
            ld *= 0.5
            ad *= 0.5
        best = current
        bx, by, bth = cx, cy, cth
        for move in range(6):
            px, py, pth = cx, cy, cth
            if move == 0:
                px += ld
            elif move == 1:
                px -= ld
            elif move == 2:
                py -= ld
            elif move == 3:
                py += ld
            elif move == 4:
                pth += ad
            else:
                pth -= ad
            sc = beam_fit(
                table,
                pool,
                bits,
                inv_res,
                ox,
                oy,
                hits,
                frees,
                px,
                py,
                pth,
                kernel,
                sigma,
                lsigma,
                free_check,
            )[0]
            evals += 1
            if sc > current:
                current = sc
                bx, by, bth = px, py, pth
        cx, cy, cth = bx, by, bth
        rounds += 1
        if not (current > best or refinement < iterations) or rounds >= max_rounds:
            break
    return cx, cy, math.atan2(math.sin(cth), math.cos(cth)), best, evals


@njit(cache=True)
def proposal(
    table: np.ndarray,
    pool: np.ndarray,
    bits: int,
    inv_res: float,
    ox: float,
    oy: float,
    hits: np.ndarray,
    frees: np.ndarray,
    mode: np.ndarray,
    prev: np.ndarray,
    odo: np.ndarray,
    odo_var: np.ndarray,
    kernel: int,
    sigma: float,
    lsigma: float,
    lrange: float,
    lstep: float,
    arange: float,
    astep: float,
    free_check: bool = True,
) -> tuple[np.ndarray, np.ndarray, float]:
    """The improved proposal (Grisetti et al. 2007, eq. 9-11) around the matcher's mode:
    poses x_j on the grid mode + [-lrange, lrange]^2 x [-arange, arange] (steps lstep,
    astep: GMapping's llsample*/lasample* parameters) are weighted by
    p(z | m, x_j) p(x_j | x_prev, u), the motion term a Gaussian of the odometry increment
    `odo` (in prev's frame) with per-axis variances odo_var. Returns the weighted mean,
    the 3x3 covariance and log eta = log sum_j of the weights (the particle's weight
    factor, eq. 12)."""
    nl = int(math.floor(2.0 * lrange / lstep + 1e-9)) + 1 if lstep > 0 else 1
    na = int(math.floor(2.0 * arange / astep + 1e-9)) + 1 if astep > 0 else 1
    n = nl * nl * na
    poses = np.empty((n, 3))
    logw = np.empty(n)
    cp = math.cos(prev[2])
    sp = math.sin(prev[2])
    k = 0
    for a in range(nl):
        for b in range(nl):
            for g in range(na):
                px = mode[0] - lrange + a * lstep
                py = mode[1] - lrange + b * lstep
                pth = mode[2] - arange + g * astep
                lik = beam_fit(
                    table,
                    pool,
                    bits,
                    inv_res,
                    ox,
                    oy,
                    hits,
                    frees,
                    px,
                    py,
                    pth,
                    kernel,
                    sigma,
                    lsigma,
                    free_check,
                )[1]
                # motion term: the pose's increment from prev against the odometry's
                dx = px - prev[0]
                dy = py - prev[1]
                rx = cp * dx + sp * dy - odo[0]
                ry = -sp * dx + cp * dy - odo[1]
                rt = pth - prev[2] - odo[2]
                rt = math.atan2(math.sin(rt), math.cos(rt))
                mot = -0.5 * (rx * rx / odo_var[0] + ry * ry / odo_var[1] + rt * rt / odo_var[2])
                poses[k, 0] = px
                poses[k, 1] = py
                poses[k, 2] = pth
                logw[k] = lik + mot
                k += 1
    lmax = logw.max()
    w = np.exp(logw - lmax)
    total = w.sum()
    w /= total
    mean = np.zeros(3)
    sn = 0.0
    cs = 0.0
    for k in range(n):
        mean[0] += w[k] * poses[k, 0]
        mean[1] += w[k] * poses[k, 1]
        sn += w[k] * math.sin(poses[k, 2])
        cs += w[k] * math.cos(poses[k, 2])
    mean[2] = math.atan2(sn, cs)
    cov = np.zeros((3, 3))
    d = np.empty(3)
    for k in range(n):
        d[0] = poses[k, 0] - mean[0]
        d[1] = poses[k, 1] - mean[1]
        d[2] = math.atan2(math.sin(poses[k, 2] - mean[2]), math.cos(poses[k, 2] - mean[2]))
        for i in range(3):
            for j in range(3):
                cov[i, j] += w[k] * d[i] * d[j]
    return mean, cov, lmax + math.log(total)


@njit(cache=True)
def cast_counts(
    hits_n: np.ndarray,
    visits: np.ndarray,
    inv_res: float,
    ox: float,
    oy: float,
    sx: float,
    sy: float,
    ends: np.ndarray,
    is_hit: np.ndarray,
) -> None:
    """GMapping's published map (its `generateMap` registration): every cell a ray
    crosses from the sensor (sx, sy) to its end, the end excluded, gains a visit; the end
    cell of a hit gains a visit and a hit. Ends in world metres; the arrays cover them."""
    x0 = (sx - ox) * inv_res
    y0 = (sy - oy) * inv_res
    for k in range(ends.shape[0]):
        x1 = (ends[k, 0] - ox) * inv_res
        y1 = (ends[k, 1] - oy) * inv_res
        dx = x1 - x0
        dy = y1 - y0
        (ix, iy, ex, ey, step_x, step_y, tdx, tdy, tmx, tmy, n_steps) = walk_start(
            x0, y0, x1, y1, dx, dy
        )
        for _ in range(n_steps):
            if ix == ex and iy == ey:
                break
            visits[iy, ix] += 1
            if tmx < tmy:
                ix += step_x
                tmx += tdx
            else:
                iy += step_y
                tmy += tdy
        if is_hit[k]:
            visits[ey, ex] += 1
            hits_n[ey, ex] += 1


@njit(cache=True)
def counts_to_percent(hits_n: np.ndarray, visits: np.ndarray, occ_thresh: float) -> np.ndarray:
    """GMapping's map message: -1 never visited, 100 where hits / visits > occ_thresh,
    else 0."""
    h, w = visits.shape
    out = np.empty((h, w), dtype=np.int8)
    for i in range(h):
        for j in range(w):
            v = visits[i, j]
            if v == 0:
                out[i, j] = -1
            elif hits_n[i, j] > occ_thresh * v:
                out[i, j] = 100
            else:
                out[i, j] = 0
    return out
