"""Numba kernels of hector's scan matcher (Kohlbrecher, von Stryk, Meyer, Klingauf,
"A Flexible and Scalable SLAM System with Full 3D Motion Estimation", SSRR 2011, sec. IV),
written from the paper's equations.

The map value M is the occupancy probability of a log-odds grid, sampled at cell centres and
interpolated bilinearly (paper eq. 4-6); the pose is refined by Gauss-Newton on
sum_i (1 - M(S_i(xi)))^2 (eq. 7-13).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _prob(logodds: np.ndarray, iy: int, ix: int) -> float:
    return 1.0 / (1.0 + math.exp(-logodds[iy, ix]))


@njit(cache=True)
def interpolate(logodds: np.ndarray, u: float, v: float) -> tuple[float, float, float, bool]:
    """(M, dM/du, dM/dv, inside) at continuous cell-centre coordinates (u, v): integer
    (u, v) is the centre of cell (row v, col u)."""
    h, w = logodds.shape
    i0 = int(math.floor(u))
    j0 = int(math.floor(v))
    if i0 < 0 or j0 < 0 or i0 + 1 >= w or j0 + 1 >= h:
        return 0.0, 0.0, 0.0, False
    fu = u - i0
    fv = v - j0
    m00 = _prob(logodds, j0, i0)
    m10 = _prob(logodds, j0, i0 + 1)
    m01 = _prob(logodds, j0 + 1, i0)
    m11 = _prob(logodds, j0 + 1, i0 + 1)
    m = (1.0 - fv) * ((1.0 - fu) * m00 + fu * m10) + fv * ((1.0 - fu) * m01 + fu * m11)
    du = (1.0 - fv) * (m10 - m00) + fv * (m11 - m01)
    dv = (1.0 - fu) * (m01 - m00) + fu * (m11 - m10)
    return m, du, dv, True


@njit(cache=True)
def gauss_newton(
    logodds: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x: float,
    y: float,
    th: float,
    iterations: int,
    max_dtheta: float,
) -> tuple[float, float, float, float]:
    """Refine the laser pose (x, y, th) against one map level.

    pts: (n, 2) scan end points in the laser frame (m). Each iteration builds
    H = sum J^T J and g = sum J^T (1 - M) with J = grad M . dS/dxi and steps by H^-1 g;
    the heading step is clamped to max_dtheta, as hector does, so one bad linearisation
    cannot spin the pose. Returns the pose and the mean residual 1 - M at it."""
    inv = 1.0 / res
    n = pts.shape[0]
    for _ in range(iterations):
        c = math.cos(th)
        s = math.sin(th)
        h00 = h01 = h02 = h11 = h12 = h22 = 0.0
        g0 = g1 = g2 = 0.0
        for k in range(n):
            px = pts[k, 0]
            py = pts[k, 1]
            wx = x + c * px - s * py
            wy = y + s * px + c * py
            m, du, dv, ok = interpolate(logodds, (wx - ox) * inv - 0.5, (wy - oy) * inv - 0.5)
            if not ok:
                continue
            gx = du * inv  # gradient per metre
            gy = dv * inv
            dth = gx * (-s * px - c * py) + gy * (c * px - s * py)
            r = 1.0 - m
            h00 += gx * gx
            h01 += gx * gy
            h02 += gx * dth
            h11 += gy * gy
            h12 += gy * dth
            h22 += dth * dth
            g0 += gx * r
            g1 += gy * r
            g2 += dth * r
        hm = np.array([[h00, h01, h02], [h01, h11, h12], [h02, h12, h22]])
        if h00 <= 0.0 or h11 <= 0.0 or h22 <= 0.0:
            break
        det = np.linalg.det(hm)
        if abs(det) < 1e-12:
            break
        step = np.linalg.solve(hm, np.array([g0, g1, g2]))
        dt = step[2]
        if dt > max_dtheta:
            dt = max_dtheta
        elif dt < -max_dtheta:
            dt = -max_dtheta
        x += step[0]
        y += step[1]
        th += dt
    # residual at the final pose
    c = math.cos(th)
    s = math.sin(th)
    total = 0.0
    count = 0
    for k in range(n):
        wx = x + c * pts[k, 0] - s * pts[k, 1]
        wy = y + s * pts[k, 0] + c * pts[k, 1]
        m, du, dv, ok = interpolate(logodds, (wx - ox) * inv - 0.5, (wy - oy) * inv - 0.5)
        if ok:
            total += 1.0 - m
            count += 1
    return x, y, th, (total / count if count else 1.0)


@njit(cache=True)
def mean_residual(
    logodds: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x: float,
    y: float,
    th: float,
) -> float:
    """Hector's own cost at one laser pose: the mean of 1 - M over the end points that fall on
    the map (1.0 when none does)."""
    inv = 1.0 / res
    c = math.cos(th)
    s = math.sin(th)
    total = 0.0
    count = 0
    for k in range(pts.shape[0]):
        wx = x + c * pts[k, 0] - s * pts[k, 1]
        wy = y + s * pts[k, 0] + c * pts[k, 1]
        m, du, dv, ok = interpolate(logodds, (wx - ox) * inv - 0.5, (wy - oy) * inv - 0.5)
        if ok:
            total += 1.0 - m
            count += 1
    return total / count if count else 1.0


@njit(cache=True)
def pose_sweep(
    logodds: np.ndarray,
    ox: float,
    oy: float,
    res: float,
    pts: np.ndarray,
    x: float,
    y: float,
    th: float,
    dxy: np.ndarray,
    dth: np.ndarray,
) -> tuple[float, float, float, float]:
    """The pose (x + dxy[i], y + dxy[j], th + dth[k]) with the lowest mean residual, and that
    residual: the start for Gauss-Newton when the prior may be outside its basin. The prior
    itself is a candidate."""
    bx, by, bth = x, y, th
    best = mean_residual(logodds, ox, oy, res, pts, x, y, th)
    for k in range(dth.shape[0]):
        for i in range(dxy.shape[0]):
            for j in range(dxy.shape[0]):
                r = mean_residual(logodds, ox, oy, res, pts, x + dxy[i], y + dxy[j], th + dth[k])
                if r < best:
                    best = r
                    bx, by, bth = x + dxy[i], y + dxy[j], th + dth[k]
    return bx, by, bth, best
