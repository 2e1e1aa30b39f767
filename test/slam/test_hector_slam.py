"""hectorSLAM core: Gauss-Newton over the map pyramid recovers a known offset with and
without odometry, map updates follow the distance / angle thresholds."""

from __future__ import annotations

import math

import numpy as np
from room_scans import simulate

from slam_bench.core.types import Pose2D
from slam_bench.slam.hector_slam import HectorSlam

A = (0.0, 0.0, 0.0)
B = (0.2, 0.1, math.radians(3.0))


def test_recovers_known_offset_from_wrong_odometry():
    core = HectorSlam()
    core.process(simulate(A, noise=0.01), Pose2D(*A))
    p = core.process(simulate(B, noise=0.01, seed=1), Pose2D(*A))  # odometry says: no motion
    assert math.hypot(p.x - B[0], p.y - B[1]) < 0.02
    assert abs(p.yaw - B[2]) < math.radians(0.5)


def test_pure_scan_matching_follows_a_path():
    core = HectorSlam(use_odometry=False)
    truth = [(0.03 * i, 0.01 * i, math.radians(0.5 * i)) for i in range(40)]
    for i, t in enumerate(truth):
        p = core.process(simulate(t, noise=0.01, seed=i), None)
    assert math.hypot(p.x - truth[-1][0], p.y - truth[-1][1]) < 0.05
    assert abs(p.yaw - truth[-1][2]) < math.radians(1.0)
    # 1.2 m travelled: the first scan plus one update per 0.4 m
    assert 3 <= core.map_updates <= 4


def test_odometry_prior_recovers_a_large_jump():
    """0.6 m between two scans is beyond the coarsest level's reach from the old pose,
    but the odometry prior puts the matcher next to the answer."""
    core = HectorSlam()
    core.process(simulate(A, noise=0.01), Pose2D(*A))
    jump = (0.6, -0.2, 0.1)
    odom = Pose2D(0.55, -0.15, 0.09)
    p = core.process(simulate(jump, noise=0.01, seed=1), odom)
    assert math.hypot(p.x - jump[0], p.y - jump[1]) < 0.03


def test_laser_pose_and_grid():
    core = HectorSlam(laser_pose=[0.3, 0.0, 0.0])
    core.process(simulate(A, noise=0.01), Pose2D(-0.3, 0.0, 0.0))
    base_b = (B[0] - 0.3 * math.cos(B[2]), B[1] - 0.3 * math.sin(B[2]), B[2])
    p = core.process(simulate(B, noise=0.01, seed=1), Pose2D(-0.3, 0.0, 0.0))
    assert math.hypot(p.x - base_b[0], p.y - base_b[1]) < 0.02
    g = core.occupancy_grid()
    assert g.resolution == 0.05 and g.data.dtype == np.int8
    row = int((0.0 - g.origin_y) / g.resolution)
    assert g.data[row, int((5.98 - g.origin_x) / g.resolution)] > 50  # east wall
    assert g.data[row, int((8.0 - g.origin_x) / g.resolution)] == -1
