"""A ring corridor (a loop) with pillars, scans simulated exactly from it, a tour once around
and wheel odometry that drifts: for the loop-closing test of the particle filter."""

from __future__ import annotations

import math

import numpy as np

from slam_bench.core.types import LaserScan, Pose2D


def _box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float, float, float]]:
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


# outer walls 16 m x 12 m, inner block 12 m x 8 m: a corridor 2 m wide all around, with
# pillars and niches so that no stretch of it looks the same along its length
WALLS = np.array(
    _box(-8.0, -6.0, 8.0, 6.0)
    + _box(-6.0, -4.0, 6.0, 4.0)
    + _box(-3.3, -5.6, -2.9, -5.2)
    + _box(2.5, -4.4, 3.1, -4.0)
    + _box(7.4, -1.5, 8.0, -0.9)
    + _box(6.0, 2.0, 6.4, 2.8)
    + _box(1.0, 5.5, 1.6, 6.0)
    + _box(-4.2, 4.0, -3.6, 4.3)
    + _box(-7.6, 0.5, -7.2, 0.9)
    + _box(-6.0, -2.6, -5.7, -1.6),
    dtype=np.float64,
)


def simulate(
    pose: np.ndarray,
    n_beams: int = 720,
    fov: float = math.radians(270.0),
    range_max: float = 30.0,
    stamp: float = 0.0,
) -> LaserScan:
    """Ranges from the laser pose (x, y, yaw) to the nearest wall along each beam."""
    x, y, yaw = (float(v) for v in pose)
    angles = -fov / 2 + fov / (n_beams - 1) * np.arange(n_beams)
    d = np.stack([np.cos(yaw + angles), np.sin(yaw + angles)], axis=1)
    p1, p2 = WALLS[:, :2], WALLS[:, 2:]
    e = p2 - p1
    w = p1 - np.array([x, y])
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(ok, t, np.inf).min(axis=1)
    return LaserScan(
        stamp=stamp,
        ranges=r.astype(np.float32),
        angle_min=float(-fov / 2),
        angle_increment=float(fov / (n_beams - 1)),
        range_min=0.05,
        range_max=range_max,
    )


def tour(step: float = 0.1, turn_step: float = 0.1) -> np.ndarray:
    """True poses once around the corridor's centre line, counter-clockwise, from the middle
    of the bottom corridor back past it by 3 m (so the start is seen again): straight
    stretches in `step` metres, turns on the spot in `turn_step` radians."""
    corners = [(7.0, -5.0), (7.0, 5.0), (-7.0, 5.0), (-7.0, -5.0), (3.0, -5.0)]
    poses = [np.array([0.0, -5.0, 0.0])]
    for cx, cy in corners:
        p = poses[-1]
        heading = math.atan2(cy - p[1], cx - p[0])
        dth = math.atan2(math.sin(heading - p[2]), math.cos(heading - p[2]))
        for k in range(1, int(math.ceil(abs(dth) / turn_step)) + 1):
            frac = min(1.0, k * turn_step / abs(dth))
            poses.append(np.array([p[0], p[1], p[2] + frac * dth]))
        p = poses[-1]
        dist = math.hypot(cx - p[0], cy - p[1])
        n = int(math.ceil(dist / step))
        for k in range(1, n + 1):
            f = k / n
            poses.append(np.array([p[0] + f * (cx - p[0]), p[1] + f * (cy - p[1]), p[2]]))
    out = np.array(poses)
    out[:, 2] = np.arctan2(np.sin(out[:, 2]), np.cos(out[:, 2]))
    return out


def odometry(
    truth: np.ndarray, scale: float = 0.03, yaw_per_m: float = 0.004, yaw_scale: float = 0.02
) -> list[Pose2D]:
    """Wheel odometry of the tour: distances read `scale` too long, turns `yaw_scale` too
    wide, and the heading creeps by yaw_per_m per metre driven. Starts at the true pose."""
    out = [Pose2D(*truth[0])]
    x, y, th = truth[0]
    for a, b in zip(truth[:-1], truth[1:]):
        c, s = math.cos(a[2]), math.sin(a[2])
        dx, dy = b[0] - a[0], b[1] - a[1]
        fx, fy = c * dx + s * dy, -s * dx + c * dy  # the step in the robot's frame
        dth = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
        dist = math.hypot(fx, fy)
        fx, fy = fx * (1 + scale), fy * (1 + scale)
        dth = dth * (1 + yaw_scale) + yaw_per_m * dist
        x += math.cos(th) * fx - math.sin(th) * fy
        y += math.sin(th) * fx + math.cos(th) * fy
        th += dth
        out.append(Pose2D(x, y, math.atan2(math.sin(th), math.cos(th))))
    return out
