"""Numba kernels of the two local scan matchers: the real-time correlative search and the
nonlinear least-squares fit on the bicubically interpolated grid (Hess et al. Sec. IV-C/V-A).

Grid convention: `prob[row, col]` (rows = y) with the corner of cell (0, 0) at (ox, oy); for
interpolation the samples sit at cell centres. Outside the grid a cell scores 0.1, as an
unknown cell does (cartographer pads its grid with the maximum correspondence cost).
All kernels release the GIL so the pose-graph thread runs beside them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

UNKNOWN = 0.1


@njit(cache=True, nogil=True, inline="always")
def _cell(prob: np.ndarray, r: int, c: int) -> float:
    h, w = prob.shape
    if 0 <= r < h and 0 <= c < w:
        return prob[r, c]
    return UNKNOWN


@njit(cache=True, nogil=True, inline="always")
def _cubic(p0: float, p1: float, p2: float, p3: float, t: float) -> tuple[float, float]:
    """Catmull-Rom cubic Hermite spline on unit spacing (ceres::CubicHermiteSpline): value and
    derivative at t in [0, 1] between p1 and p2."""
    a = 0.5 * (-p0 + 3.0 * p1 - 3.0 * p2 + p3)
    b = 0.5 * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3)
    c = 0.5 * (-p0 + p2)
    return p1 + t * (c + t * (b + t * a)), c + t * (2.0 * b + 3.0 * t * a)


@njit(cache=True, nogil=True)
def bicubic(prob: np.ndarray, u: float, v: float) -> tuple[float, float, float]:
    """Value and derivatives (d/du, d/dv) at continuous cell-centre coordinates (u = col,
    v = row), as ceres::BiCubicInterpolator evaluates them."""
    c1 = int(math.floor(u))
    r1 = int(math.floor(v))
    tu = u - c1
    tv = v - r1
    fr = np.empty(4)
    dr = np.empty(4)
    for k in range(4):
        r = r1 - 1 + k
        f, d = _cubic(
            _cell(prob, r, c1 - 1),
            _cell(prob, r, c1),
            _cell(prob, r, c1 + 1),
            _cell(prob, r, c1 + 2),
            tu,
        )
        fr[k] = f
        dr[k] = d
    f, dv = _cubic(fr[0], fr[1], fr[2], fr[3], tv)
    du, _ = _cubic(dr[0], dr[1], dr[2], dr[3], tv)
    return f, du, dv


@njit(cache=True, nogil=True)
def _cost(
    prob: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x: float,
    y: float,
    th: float,
    tx: float,
    ty: float,
    t0: float,
    w_occ: float,
    w_t: float,
    w_r: float,
    jtj: np.ndarray,
    jtr: np.ndarray,
) -> float:
    """Sum of squared residuals at (x, y, th); fills J^T J and J^T r (3 x 3, 3)."""
    n = pts.shape[0]
    s_occ = w_occ / math.sqrt(max(n, 1))
    c, s = math.cos(th), math.sin(th)
    jtj[:, :] = 0.0
    jtr[:] = 0.0
    cost = 0.0
    for i in range(n):
        px, py = pts[i, 0], pts[i, 1]
        wx = x + c * px - s * py
        wy = y + s * px + c * py
        u = (wx - ox) / res - 0.5
        v = (wy - oy) / res - 0.5
        f, fu, fv = bicubic(prob, u, v)
        r = s_occ * (1.0 - f)
        # d r / d (x, y, th): r = s_occ (1 - f(u, v)), du/dx = 1/res, dv/dy = 1/res
        gx = -s_occ * fu / res
        gy = -s_occ * fv / res
        gt = gx * (-s * px - c * py) + gy * (c * px - s * py)
        g = (gx, gy, gt)
        for a in range(3):
            jtr[a] += g[a] * r
            for b in range(3):
                jtj[a, b] += g[a] * g[b]
        cost += r * r
    # priors: translation towards the prediction, rotation towards the initial estimate
    rx, ry, rt = w_t * (x - tx), w_t * (y - ty), w_r * (th - t0)
    jtr[0] += w_t * rx
    jtr[1] += w_t * ry
    jtr[2] += w_r * rt
    jtj[0, 0] += w_t * w_t
    jtj[1, 1] += w_t * w_t
    jtj[2, 2] += w_r * w_r
    return cost + rx * rx + ry * ry + rt * rt


@njit(cache=True, nogil=True)
def least_squares_match(
    prob: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    tx: float,
    ty: float,
    w_occ: float,
    w_t: float,
    w_r: float,
    max_iter: int,
) -> tuple[float, float, float, float]:
    """Levenberg-Marquardt on cartographer's CeresScanMatcher2D cost: occupied-space residuals
    w_occ / sqrt(n) * (1 - P(T p_i)), a translation residual w_t * (t - t_target) and a
    rotation residual w_r * (theta - theta_initial). Returns the pose and the final cost."""
    jtj = np.zeros((3, 3))
    jtr = np.zeros(3)
    jtj2 = np.zeros((3, 3))
    jtr2 = np.zeros(3)
    x, y, th = x0, y0, th0
    cost = _cost(prob, ox, oy, res, pts, x, y, th, tx, ty, th0, w_occ, w_t, w_r, jtj, jtr)
    lam = 1e-4
    for _ in range(max_iter):
        a = jtj.copy()
        for k in range(3):
            a[k, k] += lam * max(jtj[k, k], 1e-9)
        step = np.linalg.solve(a, -jtr)
        nx, ny, nt = x + step[0], y + step[1], th + step[2]
        new = _cost(prob, ox, oy, res, pts, nx, ny, nt, tx, ty, th0, w_occ, w_t, w_r, jtj2, jtr2)
        if new < cost:
            done = abs(cost - new) <= 1e-6 * cost  # ceres' function tolerance
            x, y, th, cost = nx, ny, nt, new
            jtj[:, :] = jtj2
            jtr[:] = jtr2
            lam = max(lam / 3.0, 1e-9)
            if done:
                break
        else:
            lam *= 4.0
            if lam > 1e8:
                break
    return x, y, th, cost


@njit(cache=True, nogil=True)
def correlative_search(
    prob: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x0: float,
    y0: float,
    th0: float,
    angle_step: float,
    n_angles: int,
    n_lin: int,
    w_t: float,
    w_r: float,
) -> tuple[float, float, float, float]:
    """RealTimeCorrelativeScanMatcher2D: every rotation (th0 + k * angle_step, |k| <= n_angles)
    and every cell offset (|dx|, |dy| <= n_lin) scored by the mean probability of the cells
    the points fall in, times exp(-(w_t * |offset| + w_r * |angle|)^2). Returns the best pose
    and its score."""
    h, w = prob.shape
    n = pts.shape[0]
    cols = np.empty(n, dtype=np.int64)
    rows = np.empty(n, dtype=np.int64)
    best = -1.0
    bx, by, bt = x0, y0, th0
    for k in range(-n_angles, n_angles + 1):
        dth = k * angle_step
        c, s = math.cos(th0 + dth), math.sin(th0 + dth)
        for i in range(n):
            wx = x0 + c * pts[i, 0] - s * pts[i, 1]
            wy = y0 + s * pts[i, 0] + c * pts[i, 1]
            cols[i] = int(math.floor((wx - ox) / res))
            rows[i] = int(math.floor((wy - oy) / res))
        for dy in range(-n_lin, n_lin + 1):
            for dx in range(-n_lin, n_lin + 1):
                total = 0.0
                for i in range(n):
                    r = rows[i] + dy
                    cc = cols[i] + dx
                    if 0 <= r < h and 0 <= cc < w:
                        total += prob[r, cc]
                    else:
                        total += UNKNOWN
                score = total / max(n, 1)
                d = w_t * res * math.sqrt(dx * dx + dy * dy) + w_r * abs(dth)
                score *= math.exp(-d * d)
                if score > best:
                    best = score
                    bx, by, bt = x0 + dx * res, y0 + dy * res, th0 + dth
    return bx, by, bt, best


def angular_step(resolution: float, max_scan_range: float) -> float:
    """Cartographer's SearchParameters: the rotation that moves the farthest point by about
    one cell (with its 1e-3 safety margin)."""
    r = max(max_scan_range, 3.0 * resolution)
    return float((1.0 - 1e-3) * math.acos(1.0 - resolution**2 / (2.0 * r**2)))
