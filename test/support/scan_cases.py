"""The scans every adapter's conversion test reads with the original library and with the
LaserScan convention: the same beam geometries and the same awkward ranges for all of them, so
that a convention one library gets wrong shows beside the others that get it right."""

from __future__ import annotations

import math

import numpy as np
import pytest

# (angle_min, angle_increment, laser pose x, y, yaw in the base frame)
SCAN_GEOMETRIES = [
    (-math.pi / 2, math.pi / 180, (0.0, 0.0, 0.0)),  # CARMEN FLASER: 180 deg, 1 deg
    (-2.356194, 0.004363323, (0.275, 0.0, 0.0)),  # Hokuyo 270 deg, the PR2 offset
    (-0.3, 0.01, (0.1, -0.05, 0.4)),  # asymmetric, laser turned
    (1.2, -0.02, (0.0, 0.2, math.pi)),  # clockwise beams, mounted backwards
]
scan_geometries = pytest.mark.parametrize("angle_min, inc, laser", SCAN_GEOMETRIES)


def scan_ranges(low: float = 0.5, high: float = 9.0, n: int = 181) -> np.ndarray:
    """float32 ranges drawn in [low, high), with beams of no return (inf), invalid ones (nan)
    and ones below a 0.1 m range_min; a test adds the cases its library treats specially."""
    ranges = np.random.default_rng(7).uniform(low, high, n).astype(np.float32)
    ranges[::17] = np.inf  # no return
    ranges[5::23] = np.nan  # invalid
    ranges[3::29] = 0.02  # below range_min
    return ranges
