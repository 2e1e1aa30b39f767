"""Write the synthetic sequence as a ROS 1 bag in the MIT Stata layout (what Filatov et al.
replayed), through stata_bag's one writer of that layout.

Topics: /base_scan, /tf (odom_combined -> base_link at the odometry rate, base_link ->
base_laser_link at 10 Hz) and /base_odometry/odom (with the simulated forward and turn rates as
twist). Messages are written in stamp order (odometry and tf before a scan with the same
stamp), with the record time equal to the header stamp, so replaying by record time is
replaying by stamp.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.datasets.stata_bag import LASER_FRAME, StataBagWriter


@dataclass(frozen=True)
class ScanGeometry:
    angle_min: float
    angle_max: float
    angle_increment: float
    scan_time: float
    range_min: float
    range_max: float


Event = tuple[int, int, int, Callable[[], None]]  # (stamp ns, kind order, index, write)


def write_bag(
    path: Path,
    geometry: ScanGeometry,
    scans: Iterator[tuple[int, np.ndarray]],
    odom_ns: np.ndarray,
    odom_poses: np.ndarray,
    odom_vel: np.ndarray,
    laser_x: float,
    laser_tf_ns: np.ndarray,
) -> None:
    """Write a new bag at `path` (must not exist); `scans` yields (stamp ns, float32 ranges)."""
    g = geometry
    laser = Pose2D(float(laser_x), 0.0, 0.0)
    with StataBagWriter(path) as bag:

        def odom_events() -> Iterator[Event]:
            for j, ns in enumerate(odom_ns):
                x, y, yaw = (float(v) for v in odom_poses[j])
                v, w = float(odom_vel[j][0]), float(odom_vel[j][1])
                n = int(ns)
                yield n, 0, j, partial(bag.odom_tf, n, x, y, yaw)
                yield n, 1, j, partial(bag.odometry, n, x, y, yaw, v, w)

        def laser_tf_events() -> Iterator[Event]:
            for j, ns in enumerate(laser_tf_ns):
                yield int(ns), 2, j, partial(bag.laser_tf, int(ns), laser)

        def scan_events() -> Iterator[Event]:
            for k, (ns, ranges) in enumerate(scans):
                scan = LaserScan(
                    int(ns) * 1e-9,
                    np.ascontiguousarray(ranges, dtype=np.float32),
                    g.angle_min,
                    g.angle_increment,
                    g.range_min,
                    g.range_max,
                    LASER_FRAME,
                )
                yield int(ns), 3, k, partial(bag.scan, int(ns), scan, g.scan_time)

        for *_, write in heapq.merge(
            odom_events(), laser_tf_events(), scan_events(), key=lambda e: e[:3]
        ):
            write()
