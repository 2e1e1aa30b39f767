"""Timing perturbations of scans: dropped scans, stamp jitter, a constant latency vs odometry."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from slam_bench.core.types import LaserScan


def dropped(rng: np.random.Generator, fraction: float) -> bool:
    """Whether this scan is lost (never published), with probability `fraction`."""
    return bool(rng.random() < fraction)


def restamp(
    scan: LaserScan, rng: np.random.Generator | None, jitter_s: float, latency_s: float
) -> LaserScan:
    """Stamp = true stamp + latency_s + N(0, jitter_s): the scan claims a later (or noisy) time.

    Positive latency is a scan stamped late against the odometry, as a driver that stamps on
    receipt rather than on acquisition does.
    """
    noise = float(rng.standard_normal()) * jitter_s if rng is not None and jitter_s > 0 else 0.0
    return replace(scan, stamp=scan.stamp + latency_s + noise)
