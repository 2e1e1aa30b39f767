"""Scans simulated exactly from a known polygonal room, for the scan-matcher tests."""

from __future__ import annotations

import numpy as np

from slam_bench.core.types import LaserScan

# walls of a 10 m x 8 m room with a pillar and an alcove, as segments (x1, y1, x2, y2)
ROOM = np.array(
    [
        (-4.0, -3.0, 6.0, -3.0),
        (6.0, -3.0, 6.0, 5.0),
        (6.0, 5.0, 1.0, 5.0),
        (1.0, 5.0, 1.0, 3.5),
        (1.0, 3.5, -1.0, 3.5),
        (-1.0, 3.5, -1.0, 5.0),
        (-1.0, 5.0, -4.0, 5.0),
        (-4.0, 5.0, -4.0, -3.0),
        (2.0, 0.5, 2.6, 0.5),
        (2.6, 0.5, 2.6, 1.3),
        (2.6, 1.3, 2.0, 1.3),
        (2.0, 1.3, 2.0, 0.5),
        (-2.5, -1.0, -1.5, -2.0),
    ],
    dtype=np.float64,
)


def simulate(
    pose: tuple[float, float, float],
    n_beams: int = 720,
    fov: float = np.radians(270.0),
    range_max: float = 30.0,
    noise: float = 0.0,
    seed: int = 0,
    stamp: float = 0.0,
) -> LaserScan:
    """Ranges from `pose` (x, y, yaw of the laser) to the nearest wall along each beam."""
    x, y, yaw = pose
    angles = -fov / 2 + fov / (n_beams - 1) * np.arange(n_beams)
    d = np.stack([np.cos(yaw + angles), np.sin(yaw + angles)], axis=1)  # (n, 2)
    p1, p2 = ROOM[:, :2], ROOM[:, 2:]
    e = p2 - p1  # (m, 2)
    w = p1 - np.array([x, y])  # (m, 2)
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(ok, t, np.inf).min(axis=1)
    if noise > 0:
        r = r + np.random.default_rng(seed).normal(0.0, noise, r.shape)
    return LaserScan(
        stamp=stamp,
        ranges=r.astype(np.float32),
        angle_min=float(-fov / 2),
        angle_increment=float(fov / (n_beams - 1)),
        range_min=0.05,
        range_max=range_max,
    )
