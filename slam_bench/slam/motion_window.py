"""How far off the odometry prior of a scan can be, from how far the robot moved since the last
scan: the window a scan matcher must search when the motion between scans is large.

Wheel odometry errs in proportion to the motion (Thrun et al., Probabilistic Robotics, the
odometry motion model: alpha terms per metre and per radian). At 40 Hz the motion between
scans is ~2 cm / ~1 degree and the prior is within any matcher's reach; at ~1 Hz (old logs:
median 1 m and 17 degrees between scans) the raw Intel log's odometry is off by 2.6 degrees
median, 7 degrees p95 per step (measured against its GMapping-corrected poses), which carries
a hit 10 m away 1.2 m off its wall: outside tinySLAM's hole and hector's coarsest cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OdometryErrorModel:
    """Bound on the odometry error of one step (roughly 3 sigma of real wheel odometry)."""

    xy_per_m: float = 0.15  # m of position error per metre driven
    yaw_per_rad: float = 0.25  # rad of heading error per radian turned
    yaw_per_m: float = 0.1  # rad of heading error per metre driven (slip, uneven wheels)
    # caps: a bigger odometry jump between scans is a glitch of the log, not motion, and the
    # sweep's cost grows with the window's volume (at the caps ~5,000-7,000 candidate poses)
    max_xy: float = 0.5  # m
    max_yaw: float = 0.5  # rad

    def window(self, increment: np.ndarray) -> tuple[float, float]:
        """(xy, yaw) half-widths of the region around the prior that holds the true pose,
        for the odometry increment [dx, dy, dyaw] since the last scan."""
        d = math.hypot(float(increment[0]), float(increment[1]))
        a = abs(math.atan2(math.sin(float(increment[2])), math.cos(float(increment[2]))))
        return (
            min(self.xy_per_m * d, self.max_xy),
            min(self.yaw_per_rad * a + self.yaw_per_m * d, self.max_yaw),
        )


def sweep_offsets(half_width: float, step: float) -> np.ndarray:
    """Symmetric offsets -half_width..half_width spaced at most `step` apart, zero included;
    [0] when the window is narrower than one step (nothing to sweep)."""
    if step <= 0 or half_width < step:
        return np.zeros(1)
    n = int(math.ceil(half_width / step - 1e-9))
    return np.linspace(-half_width, half_width, 2 * n + 1)
