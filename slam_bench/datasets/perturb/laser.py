"""Laser perturbations: each takes one LaserScan (and an RNG) and returns the scan to publish.

Only valid returns (types.py's rule) are touched by the noise-like ones, so "no return" stays
"no return"; the ones that remove beams write +inf, the convention's "no return".
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from slam_bench.core.types import LaserScan, Pose2D


def _valid(scan: LaserScan) -> np.ndarray:
    """LaserScan.valid_mask in two comparisons (nan and inf fail them): half its cost."""
    r = scan.ranges
    return (r >= np.float32(scan.range_min)) & (r < np.float32(scan.range_max))


def range_noise(
    scan: LaserScan, rng: np.random.Generator, sigma: float, relative: float
) -> LaserScan:
    """Gaussian noise on valid ranges: std = sigma + relative * range (metres).

    One float32 draw per beam, valid or not: cheaper than gathering the valid ones, and the
    draws of a beam do not depend on which others returned.
    """
    r = scan.ranges
    noise = rng.standard_normal(len(r), dtype=np.float32)
    if relative:  # ranges capped at range_max first: inf * noise + inf could be inf - inf
        rr = np.minimum(r, np.float32(scan.range_max))
        noise *= np.float32(sigma) + np.float32(relative) * rr
    else:
        noise *= np.float32(sigma)
    noise += r
    np.maximum(noise, np.float32(scan.range_min), out=noise)  # noise never yields "no return"
    return replace(scan, ranges=np.where(_valid(scan), noise, r))


def beam_dropout(scan: LaserScan, rng: np.random.Generator, fraction: float) -> LaserScan:
    """Each beam lost (no return) with probability `fraction`, independently."""
    out = scan.ranges.copy()
    out[rng.random(len(out), dtype=np.float32) < fraction] = np.inf
    return replace(scan, ranges=out)


def sector_dropout(
    scan: LaserScan, rng: np.random.Generator, sectors: int, width_deg: float
) -> LaserScan:
    """`sectors` contiguous sectors of `width_deg` each, at random bearings, lose every beam."""
    n = len(scan.ranges)
    width = min(n, int(round(math.radians(width_deg) / abs(scan.angle_increment))))
    out = scan.ranges.copy()
    if width == 0 or n == 0:
        return replace(scan, ranges=out)
    starts = rng.integers(0, n - width + 1, size=sectors)
    idx = (starts[:, None] + np.arange(width)[None, :]).ravel()
    out[idx] = np.inf
    return replace(scan, ranges=out)


def fov_crop(scan: LaserScan, fov_deg: float) -> LaserScan:
    """A narrower sensor: keep the beams within fov_deg/2 of the scan's middle bearing."""
    n = len(scan.ranges)
    keep = min(n, int(math.floor(math.radians(fov_deg) / abs(scan.angle_increment))) + 1)
    first = (n - keep) // 2
    return replace(
        scan,
        ranges=scan.ranges[first : first + keep],
        angle_min=scan.angle_min + first * scan.angle_increment,
    )


def max_range_clip(scan: LaserScan, max_range: float) -> LaserScan:
    """A shorter-range sensor: readings at or beyond max_range become no return."""
    if max_range >= scan.range_max:
        return scan
    out = scan.ranges.copy()
    out[~(out < max_range)] = np.inf  # nan too: already no return, now the same +inf
    return replace(scan, ranges=out, range_max=max_range)


def spurious_returns(scan: LaserScan, rng: np.random.Generator, fraction: float) -> LaserScan:
    """A fraction of beams (people walking by) read a uniform range between range_min and their own.

    A beam without a return gets one nearer than range_max.
    """
    r = scan.ranges
    hit = np.flatnonzero(rng.random(len(r), dtype=np.float32) < fraction)
    far = r[hit]  # only the hit beams are looked at: a few percent of the scan
    lo, hi = np.float32(scan.range_min), np.float32(scan.range_max)
    far = np.where((far >= lo) & (far < hi), far, hi)
    out = r.copy()
    out[hit] = lo + rng.random(len(hit), dtype=np.float32) * (far - lo)
    return replace(scan, ranges=out)


def told_laser_pose(true_pose: Pose2D, dx: float, dy: float, dyaw_deg: float) -> Pose2D:
    """The extrinsic the SLAM is told: the true laser pose composed with (dx, dy, dyaw).

    The ranges are what the laser measured where it truly sits; only what the SLAM is told
    about its mount is wrong (a miscalibrated URDF). Regenerating the ranges as if the laser sat
    elsewhere would need the world, and would be a different sensor, not a mount error.
    """
    c, s = math.cos(true_pose.yaw), math.sin(true_pose.yaw)
    return Pose2D(
        true_pose.x + c * dx - s * dy,
        true_pose.y + s * dx + c * dy,
        true_pose.yaw + math.radians(dyaw_deg),
    )
