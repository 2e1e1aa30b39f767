"""vinySLAM core on scans simulated from a known room: recovers a known offset from the
odometry prediction, tracks a path whose odometry drifts, is deterministic for a seed,
handles laser_pose, and publishes unknown where it never looked."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from room_scans import simulate

from slam_bench.core.geometry import compose, relative
from slam_bench.core.types import Pose2D
from slam_bench.errors import ConfigError
from slam_bench.slam.viny_slam import VinySlam, point_weights

A = (0.0, 0.0, 0.0)
B = (0.06, -0.04, math.radians(1.5))  # truth of the next scan; odometry still says A


def _settled(core: VinySlam, pose=A, n: int = 10) -> None:
    """A few scans from one pose so the slowly accumulating TBM masses show the walls."""
    for i in range(n):
        core.process(simulate(pose, noise=0.01, seed=10 + i), Pose2D(*pose))


def _second_pose(seed: int, **kw) -> Pose2D:
    core = VinySlam(seed=seed, **kw)
    _settled(core)
    return core.process(simulate(B, noise=0.01, seed=1), Pose2D(*A))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_known_offset(seed):
    """7 cm and 1.5 deg off the prediction: one scan's search (2 cm / 0.01 rad samples, at
    most 100) with the original's nearest-cell score lands within 3 cm, the plateau of that
    score on 5 cm cells."""
    p = _second_pose(seed, bilinear=False)
    assert math.hypot(p.x - B[0], p.y - B[1]) < 0.03
    assert abs(p.yaw - B[2]) < math.radians(0.4)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_known_offset_bilinear(seed):
    """The same with the default bilinear score: the heading as well, the position within
    5 cm only. On this map (10 scans from one pose) the interpolated score itself peaks
    3.5-4.7 cm from the truth, for every seed of the search (a bias of that score on a map
    seen from one viewpoint; over a run the views average it out: see viny_slam.py)."""
    p = _second_pose(seed)
    assert math.hypot(p.x - B[0], p.y - B[1]) < 0.05
    assert abs(p.yaw - B[2]) < math.radians(0.4)


def test_deterministic_for_a_seed():
    assert _second_pose(5) == _second_pose(5)
    assert _second_pose(5) != _second_pose(6)


def _path(n: int) -> np.ndarray:
    """A 3 m arc through the room, turning 60 deg, laser poses (n, 3)."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([-2.0 + 3.0 * s, -1.0 + 2.0 * s**2, math.radians(60.0) * s])


def test_tracks_a_path_that_odometry_gets_wrong():
    """Odometry with a 5 % scale error and 0.1 deg of heading drift per step (ends 0.37 m
    and 10 deg off); the core, scan-matched every step, must stay within 8 cm and end within
    7 cm and 1 deg (seeds 0-5 end at 1.5-5.5 cm)."""
    truth = _path(100)
    core = VinySlam(seed=3)
    odom = truth[0].copy()
    _settled(core, tuple(truth[0]), n=5)
    errs = []
    for k in range(1, len(truth)):
        step = relative(truth[k - 1], truth[k])
        step = np.array([step[0] * 1.05, step[1] * 1.05, step[2] + math.radians(0.1)])
        odom = compose(odom, step)
        p = core.process(simulate(tuple(truth[k]), noise=0.01, seed=100 + k), Pose2D(*odom))
        errs.append(math.hypot(p.x - truth[k, 0], p.y - truth[k, 1]))
    odom_err = math.hypot(odom[0] - truth[-1, 0], odom[1] - truth[-1, 1])
    assert odom_err > 0.3
    assert errs[-1] < 0.07 and max(errs) < 0.08, (errs[-1], max(errs))
    assert abs(math.remainder(p.yaw - truth[-1, 2], 2 * math.pi)) < math.radians(1.0)


def test_laser_pose_is_applied():
    lp = (0.3, 0.0, 0.0)
    core = VinySlam(laser_pose=list(lp), seed=0, bilinear=False)
    base_a = (-0.3, 0.0, 0.0)  # laser at A
    for i in range(10):
        core.process(simulate(A, noise=0.01, seed=10 + i), Pose2D(*base_a))
    base_b = compose(np.array(B), -np.array(lp))  # laser at B (yaw of lp is 0)
    p = core.process(simulate(B, noise=0.01, seed=1), Pose2D(*base_a))
    assert math.hypot(p.x - base_b[0], p.y - base_b[1]) < 0.03


def test_grid_unknown_outside_and_walls_occupied():
    core = VinySlam()
    _settled(core, n=5)
    g = core.occupancy_grid()
    assert g.data.dtype == np.int8 and g.resolution == 0.05

    def at(x, y):
        row = int((y - g.origin_y) / g.resolution)
        return int(g.data[row, int((x - g.origin_x) / g.resolution)])

    assert 0 <= at(3.0, 0.0) < 10  # free floor in front of the laser
    assert at(6.02, 0.0) > 50  # the east wall (x = 6)
    assert at(7.0, 0.0) == -1  # beyond the wall: never observed
    assert at(-3.0, 0.0) == -1  # behind the laser (270 deg field of view)


def test_point_weights():
    hits = np.array(
        [
            [1.0, 0.0],
            [0.0, 4.0],
            [math.cos(0.55), math.sin(0.55)],
            [math.cos(math.pi / 4), math.sin(math.pi / 4)],
        ]
    )
    w = point_weights(hits, np.array([1.0, 4.0, 1.0, 1.0]))
    # |cos 0| = 1 > 0.9: 3; beam at 90 deg: |sin| + |cos| = 1, times sqrt(4);
    # |cos 0.55| = 0.85: 2; 45 deg: sqrt(2)
    assert w == pytest.approx([3.0, 2.0, 2.0, math.sqrt(2.0)])


def test_unknown_parameter_is_an_error():
    with pytest.raises(ConfigError, match="sigma_xyz"):
        VinySlam(sigma_xyz=0.1)
    with pytest.raises(ConfigError, match="laser_pose"):
        VinySlam(laser_pose=[0.0, 1.0])


def test_config_file_holds_the_defaults():
    """config/viny_slam.yaml documents the defaults with their sources: it must say what the
    core does (every key, the same value)."""
    from slam_bench.core.safe_yaml import load_yaml
    from slam_bench.errors import ConfigError
    from slam_bench.slam.viny_slam import DEFAULTS

    path = Path(__file__).resolve().parents[1] / "config" / "viny_slam.yaml"
    params = load_yaml(path.read_text(), str(path), ConfigError)["/**"]["ros__parameters"]
    assert set(params) == set(DEFAULTS)
    for key, value in DEFAULTS.items():
        assert params[key] == value, key
