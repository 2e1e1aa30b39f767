"""Loop-closure scan matching: branch-and-bound over precomputed max-grids (Hess et al.
Sec. V-C, Algorithm 3; cartographer's FastCorrelativeScanMatcher2D).

For height h the precomputed grid holds, for each cell, the maximum of the submap over the
2^h x 2^h block of cells starting there, so a candidate of height h (a block of 2^h x 2^h
pixel-accurate offsets for one rotation) scores an upper bound of every offset in its block.
Depth-first search takes the best child first and prunes any subtree whose bound is not above
the best complete score found so far (initially the minimum score), which is exact: it
returns the best pixel-accurate candidate above min_score, as exhaustive search would.
Scores are on cartographer's scale: values quantised to 0..255 over [0.1, 0.9].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slam_bench.slam.cartographer.matching_kernels import angular_step

P_MIN, P_MAX = 0.1, 0.9


def quantize(prob: np.ndarray) -> np.ndarray:
    """Probabilities in [0.1, 0.9] -> uint8 0..255 (cartographer's precomputation grids)."""
    q = np.rint((np.clip(prob, P_MIN, P_MAX) - P_MIN) * (255.0 / (P_MAX - P_MIN)))
    return q.astype(np.uint8)


class PrecomputationStack:
    """The max-grids of one submap, heights 0..depth-1, in one uint8 array.

    `grids[h, r + pad, c + pad]` = max of the submap over rows [r, r + 2^h) and columns
    [c, c + 2^h) (cells outside the submap count 0); pad = 2^(depth-1) - 1 so blocks that
    start left of / below the submap are represented too.
    """

    def __init__(self, prob: np.ndarray, depth: int) -> None:
        self.depth = int(depth)
        self.pad = 2 ** (self.depth - 1) - 1
        h, w = prob.shape
        p = self.pad
        # room for blocks starting up to pad cells before the grid and reading up to 2^(d-1)
        # cells past its end
        base = np.zeros((h + 2 * p + 1, w + 2 * p + 1), dtype=np.uint8)
        base[p : p + h, p : p + w] = quantize(prob)
        grids = np.zeros((self.depth,) + base.shape, dtype=np.uint8)
        grids[0] = base
        for k in range(1, self.depth):
            s = 2 ** (k - 1)
            prev = grids[k - 1]
            cur = prev.copy()
            np.maximum(cur[:, :-s], prev[:, s:], out=cur[:, :-s])
            cur2 = cur.copy()
            np.maximum(cur2[:-s, :], cur[s:, :], out=cur2[:-s, :])
            grids[k] = cur2
        self.grids = grids


@njit(cache=True, nogil=True)
def _score(grid: np.ndarray, cols: np.ndarray, rows: np.ndarray, dx: int, dy: int, pad: int) -> int:
    h, w = grid.shape
    total = 0
    for i in range(cols.shape[0]):
        r = rows[i] + dy + pad
        c = cols[i] + dx + pad
        if 0 <= r < h and 0 <= c < w:
            total += grid[r, c]
    return total


@njit(cache=True, nogil=True)
def branch_and_bound(
    grids: np.ndarray,
    pad: int,
    cols: np.ndarray,
    rows: np.ndarray,
    wx: int,
    wy: int,
    min_total: int,
) -> tuple[int, int, int, int]:
    """Best (rotation index, dx, dy) over offsets |dx| <= wx, |dy| <= wy of the discretised
    scans `cols/rows` (n_rot, n_pts), with total score > min_total; (-1, 0, 0, -1) if none.
    Returns (rotation, dx, dy, total of quantised cell values)."""
    depth = grids.shape[0]
    top = depth - 1
    step = 1 << top
    n_rot = cols.shape[0]
    nx = (2 * wx) // step + 1
    ny = (2 * wy) // step + 1
    n_top = n_rot * nx * ny
    cap = n_top + 4 * depth + 8
    st_h = np.empty(cap, dtype=np.int64)
    st_r = np.empty(cap, dtype=np.int64)
    st_x = np.empty(cap, dtype=np.int64)
    st_y = np.empty(cap, dtype=np.int64)
    st_s = np.empty(cap, dtype=np.int64)
    # top-level candidates, pushed in ascending score so the best is popped first
    ts = np.empty(n_top, dtype=np.int64)
    tr = np.empty(n_top, dtype=np.int64)
    tx = np.empty(n_top, dtype=np.int64)
    ty = np.empty(n_top, dtype=np.int64)
    k = 0
    for r in range(n_rot):
        for iy in range(ny):
            for ix in range(nx):
                dx = -wx + ix * step
                dy = -wy + iy * step
                tr[k], tx[k], ty[k] = r, dx, dy
                ts[k] = _score(grids[top], cols[r], rows[r], dx, dy, pad)
                k += 1
    order = np.argsort(ts, kind="mergesort")
    sp = 0
    for j in range(n_top):
        i = order[j]
        st_h[sp], st_r[sp], st_x[sp], st_y[sp], st_s[sp] = top, tr[i], tx[i], ty[i], ts[i]
        sp += 1
    best_s, best_r, best_x, best_y = min_total, -1, 0, 0
    cs = np.empty(4, dtype=np.int64)
    cx = np.empty(4, dtype=np.int64)
    cy = np.empty(4, dtype=np.int64)
    while sp > 0:
        sp -= 1
        h, r, x, y, s = st_h[sp], st_r[sp], st_x[sp], st_y[sp], st_s[sp]
        if s <= best_s:
            continue
        if h == 0:
            best_s, best_r, best_x, best_y = s, r, x, y
            continue
        half = 1 << (h - 1)
        m = 0
        for oy in (0, half):
            for ox in (0, half):
                if x + ox > wx or y + oy > wy:
                    continue
                cx[m], cy[m] = x + ox, y + oy
                cs[m] = _score(grids[h - 1], cols[r], rows[r], x + ox, y + oy, pad)
                m += 1
        # push ascending so the best child is explored first
        idx = np.argsort(cs[:m], kind="mergesort")
        for j in range(m):
            q = idx[j]
            if cs[q] > best_s:
                st_h[sp], st_r[sp], st_x[sp], st_y[sp], st_s[sp] = h - 1, r, cx[q], cy[q], cs[q]
                sp += 1
    return best_r, best_x, best_y, best_s


@njit(cache=True, nogil=True)
def exhaustive(
    grid0: np.ndarray, pad: int, cols: np.ndarray, rows: np.ndarray, wx: int, wy: int
) -> tuple[int, int, int, int]:
    """Every pixel-accurate candidate scored on the full-resolution grid (the reference the
    branch-and-bound must equal)."""
    best_s, best_r, best_x, best_y = -1, -1, 0, 0
    for r in range(cols.shape[0]):
        for dy in range(-wy, wy + 1):
            for dx in range(-wx, wx + 1):
                s = _score(grid0, cols[r], rows[r], dx, dy, pad)
                if s > best_s:
                    best_s, best_r, best_x, best_y = s, r, dx, dy
    return best_r, best_x, best_y, best_s


def discretize_scans(
    points: np.ndarray,
    pose: np.ndarray,
    origin: tuple[float, float],
    resolution: float,
    angular_window: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells (n_rot, n_pts) of the points under every rotation pose.yaw + k * step around
    the initial pose, and the rotation offsets (n_rot,)."""
    step = angular_step(resolution, float(np.max(np.hypot(points[:, 0], points[:, 1]))))
    n = int(math.ceil(angular_window / step))
    dth = np.arange(-n, n + 1) * step
    th = pose[2] + dth
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    wx = pose[0] + c * points[None, :, 0] - s * points[None, :, 1]
    wy = pose[1] + s * points[None, :, 0] + c * points[None, :, 1]
    cols = np.floor((wx - origin[0]) / resolution).astype(np.int64)
    rows = np.floor((wy - origin[1]) / resolution).astype(np.int64)
    return cols, rows, dth


def score_of_total(total: int, n_points: int) -> float:
    """Quantised total -> mean probability (cartographer's score)."""
    return P_MIN + (P_MAX - P_MIN) * total / (255.0 * max(n_points, 1))


def total_of_score(score: float, n_points: int) -> int:
    """The largest total whose score is still below `score` (so 'total > it' = 'score >=')."""
    return int(math.ceil((score - P_MIN) / (P_MAX - P_MIN) * 255.0 * n_points)) - 1


def match_full(
    stack: PrecomputationStack,
    origin: tuple[float, float],
    resolution: float,
    points: np.ndarray,
    pose: np.ndarray,
    linear_window: float,
    angular_window: float,
    min_score: float,
) -> tuple[np.ndarray, float] | None:
    """Best pose (local frame of the submap's grid) within the windows around `pose`, and its
    score, or None when nothing reaches min_score."""
    if len(points) == 0:
        return None
    cols, rows, dth = discretize_scans(points, pose, origin, resolution, angular_window)
    w = int(math.ceil(linear_window / resolution))
    r, dx, dy, total = branch_and_bound(
        stack.grids, stack.pad, cols, rows, w, w, total_of_score(min_score, len(points))
    )
    if r < 0:
        return None
    best = np.array([pose[0] + dx * resolution, pose[1] + dy * resolution, pose[2] + dth[r]])
    return best, score_of_total(total, len(points))
