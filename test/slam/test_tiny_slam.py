"""tinySLAM core: recovers a known offset from the odometry prediction, is deterministic for
a seed, handles laser_pose, and publishes unknown where it never looked."""

from __future__ import annotations

import math

import numpy as np
import pytest
from room_scans import simulate

from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError
from slam_bench.slam.tiny_slam import TinySlam

A = (0.0, 0.0, 0.0)
B = (0.2, 0.1, math.radians(3.0))  # truth of the second scan; odometry still says A


def _second_pose(seed: int, **kw) -> Pose2D:
    core = TinySlam(seed=seed, **kw)
    for i in range(3):  # a few scans from A so the map has settled walls
        core.process(simulate(A, noise=0.01, seed=10 + i), Pose2D(*A))
    return core.process(simulate(B, noise=0.01, seed=1), Pose2D(*A))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_known_offset(seed):
    p = _second_pose(seed)
    assert math.hypot(p.x - B[0], p.y - B[1]) < 0.03
    assert abs(p.yaw - B[2]) < math.radians(0.7)


def test_deterministic_for_a_seed():
    assert _second_pose(5) == _second_pose(5)


def test_laser_pose_is_applied():
    lp = Pose2D(0.3, 0.0, 0.0)
    core = TinySlam(laser_pose=[lp.x, lp.y, lp.yaw])
    base_a = (-0.3, 0.0, 0.0)  # laser at A
    for i in range(3):
        core.process(simulate(A, noise=0.01, seed=10 + i), Pose2D(*base_a))
    yaw = B[2]
    base_b = (B[0] - 0.3 * math.cos(yaw), B[1] - 0.3 * math.sin(yaw), yaw)  # laser at B
    p = core.process(simulate(B, noise=0.01, seed=1), Pose2D(*base_a))
    assert math.hypot(p.x - base_b[0], p.y - base_b[1]) < 0.03


def test_grid_unknown_outside_and_walls_occupied():
    core = TinySlam()
    for i in range(5):
        core.process(simulate(A, noise=0.005, seed=i), Pose2D(*A))
    g = core.occupancy_grid()
    assert g.data.dtype == np.int8 and g.resolution == 0.05

    def at(x, y):
        return int(
            g.data[int((y - g.origin_y) / g.resolution), int((x - g.origin_x) / g.resolution)]
        )

    assert at(3.0, 0.0) < 20  # free floor in front of the laser
    assert at(6.0, 0.0) > 50  # the east wall (x = 6)
    assert at(8.0, 0.0) == -1  # beyond the wall: never touched (half a hole is 0.3 m)
    assert at(-3.0, 0.0) == -1  # behind the laser (270 deg field of view)


def test_unknown_parameter_is_an_error():
    with pytest.raises(ConfigError, match="sigma_xyz"):
        TinySlam(sigma_xyz=0.1)
    with pytest.raises(ConfigError, match="laser_pose"):
        TinySlam(laser_pose=[0.0, 1.0])
