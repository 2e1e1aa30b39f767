"""Hokuyo-UTM-30LX-like scans: exact ray/segment ranges, then the sensor's imperfections.

Range convention (matches core.types.LaserScan): a beam that hits nothing within range_max
reads +inf; a dropout (no echo, e.g. dark or glancing surface) also reads +inf; a spurious
max-range echo reads exactly range_max (invalid under `r < range_max`, but a naive consumer
that accepts r <= range_max sees a phantom hit, as with a real UTM). Noise is Gaussian on
valid ranges. Scans are instantaneous (the message says time_increment = 0).

The kernel culls by angle: each segment only tests the beams inside the angular interval it
subtends, so the cost is ~beams x (segments per beam) rather than beams x all segments.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _cast(
    poses: np.ndarray,
    segs: np.ndarray,
    angle_min: float,
    inc: float,
    n: int,
    range_min: float,
    range_max: float,
) -> np.ndarray:
    m = poses.shape[0]
    out = np.empty((m, n), dtype=np.float64)
    two_pi = 2.0 * math.pi
    dirs_c = np.empty(n)
    dirs_s = np.empty(n)
    for j in range(m):
        ox, oy, th = poses[j, 0], poses[j, 1], poses[j, 2]
        for i in range(n):
            a = th + angle_min + inc * i
            dirs_c[i] = math.cos(a)
            dirs_s[i] = math.sin(a)
            out[j, i] = math.inf
        for k in range(segs.shape[0]):
            ax = segs[k, 0] - ox
            ay = segs[k, 1] - oy
            bx = segs[k, 2] - ox
            by = segs[k, 3] - oy
            ex = bx - ax
            ey = by - ay
            a1 = math.atan2(ay, ax) - th
            a2 = math.atan2(by, bx) - th
            d = a2 - a1
            d = (d + math.pi) % two_pi - math.pi
            lo = a1 if d >= 0.0 else a2
            span = abs(d)
            lo = (lo + math.pi) % two_pi - math.pi
            for shift in (-two_pi, 0.0, two_pi):
                i0 = int(math.floor((lo + shift - angle_min) / inc)) - 1
                i1 = int(math.ceil((lo + shift + span - angle_min) / inc)) + 1
                if i1 < 0 or i0 > n - 1:
                    continue
                if i0 < 0:
                    i0 = 0
                if i1 > n - 1:
                    i1 = n - 1
                for i in range(i0, i1 + 1):
                    dx = dirs_c[i]
                    dy = dirs_s[i]
                    den = dx * ey - dy * ex
                    if den == 0.0:
                        continue
                    t = (ax * ey - ay * ex) / den
                    s = (ax * dy - ay * dx) / den
                    if t >= range_min and 0.0 <= s <= 1.0 and t < out[j, i]:
                        out[j, i] = t
        for i in range(n):
            if out[j, i] >= range_max:
                out[j, i] = math.inf
    return out


def true_ranges(
    laser_poses: np.ndarray,
    segments: np.ndarray,
    angle_min: float,
    angle_increment: float,
    beams: int,
    range_min: float,
    range_max: float,
) -> np.ndarray:
    """(m, beams) float64 exact ranges from laser poses (x, y, yaw); inf beyond range_max."""
    poses = np.ascontiguousarray(laser_poses, dtype=np.float64).reshape(-1, 3)
    segs = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    return _cast(
        poses,
        segs,
        float(angle_min),
        float(angle_increment),
        int(beams),
        float(range_min),
        float(range_max),
    )


def add_sensor_effects(
    ranges: np.ndarray,
    sigma: float,
    dropout: float,
    spurious: float,
    range_min: float,
    range_max: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """float32 readings: noise on valid returns, dropouts -> inf, spurious -> range_max."""
    r = ranges.copy()
    finite = np.isfinite(r)
    noise = rng.standard_normal(r.shape)
    drop = rng.random(r.shape) < dropout
    ghost = rng.random(r.shape) < spurious
    if sigma > 0:
        r[finite] += sigma * noise[finite]
        # Noise must not turn a valid return into an invalid one or vice versa.
        top = float(np.nextafter(np.float32(range_max), np.float32(0.0)))
        r[finite] = np.clip(r[finite], range_min, top)
    r[drop] = np.inf
    r[ghost & ~drop] = range_max
    return r.astype(np.float32)
