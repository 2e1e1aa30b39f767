"""A small in-memory event stream for the perturbation tests: known ranges, known odometry."""

from __future__ import annotations

import math

import numpy as np

from slam_bench.core.types import LaserScan, OdomSample

N_BEAMS = 360


def scan_at(stamp: float, i: int = 0) -> LaserScan:
    """A 270-degree scan of a room-like profile between 1 and 9 m, some beams without a return."""
    a = np.linspace(-3 * math.pi / 4, 3 * math.pi / 4, N_BEAMS)
    r = (5.0 + 4.0 * np.sin(3 * a + 0.1 * i)).astype(np.float32)
    r[::37] = np.inf  # no return
    return LaserScan(stamp, r, float(a[0]), float(a[1] - a[0]), 0.1, 30.0)


def odom_at(stamp: float) -> OdomSample:
    """A circle of radius 2 m at 0.5 m/s (heading tangent)."""
    w = 0.25
    return OdomSample(
        stamp,
        2.0 * math.sin(w * stamp),
        2.0 * (1 - math.cos(w * stamp)),
        math.atan2(math.sin(w * stamp), math.cos(w * stamp)),
    )


def events(n_scans: int = 200) -> list[LaserScan | OdomSample]:
    """Log order: four odometry samples (40 Hz) per scan (10 Hz)."""
    out: list[LaserScan | OdomSample] = []
    for i in range(n_scans):
        for k in range(4):
            out.append(odom_at(0.1 * i + 0.025 * k))
        out.append(scan_at(0.1 * i + 0.05, i))
    return out
