"""Cartographer's MotionFilter: a scan becomes a node (and is inserted into the submaps)
only when enough time passed or the pose moved far enough since the last inserted one."""

from __future__ import annotations

import math

import numpy as np

from slam_bench.core.geometry import relative


class MotionFilter:
    def __init__(self, max_time_s: float, max_distance_m: float, max_angle_rad: float) -> None:
        self.max_time_s = float(max_time_s)
        self.max_distance_m = float(max_distance_m)
        self.max_angle_rad = float(max_angle_rad)
        self.last_stamp: float | None = None
        self.last_pose: np.ndarray | None = None

    def is_similar(self, stamp: float, pose: np.ndarray) -> bool:
        """True = drop the scan; otherwise it is remembered as the last inserted one."""
        if self.last_pose is not None and self.last_stamp is not None:
            d = relative(self.last_pose, pose)
            if (
                abs(stamp - self.last_stamp) <= self.max_time_s
                and math.hypot(d[0], d[1]) <= self.max_distance_m
                and abs(d[2]) <= self.max_angle_rad
            ):
                return True
        self.last_stamp, self.last_pose = stamp, pose.copy()
        return False
