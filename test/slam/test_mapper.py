"""LogOddsMapper: free along rays, occupied at hits, growth keeps content, unknown stays -1."""

from __future__ import annotations

import numpy as np

from slam_bench.core.types import LaserScan, Pose2D
from slam_bench.slam.mapper import LogOddsMapper


def _scan(ranges, angle_min=0.0, inc=0.01, rmax=30.0) -> LaserScan:
    return LaserScan(
        stamp=0.0,
        ranges=np.asarray(ranges, dtype=np.float32),
        angle_min=angle_min,
        angle_increment=inc,
        range_min=0.1,
        range_max=rmax,
    )


def _value_at(m: LogOddsMapper, x: float, y: float) -> int:
    g = m.to_occupancy_grid()
    col = int(np.floor((x - g.origin_x) / g.resolution))
    row = int(np.floor((y - g.origin_y) / g.resolution))
    return int(g.data[row, col])


def test_ray_free_and_hit_occupied():
    m = LogOddsMapper(resolution=0.05)
    for _ in range(3):
        m.integrate(Pose2D(0.0, 0.0, 0.0), _scan([2.02]))
    for x in np.arange(0.03, 1.98, 0.05):
        assert 0 <= _value_at(m, x, 0.01) < 50, x
    assert _value_at(m, 2.02, 0.01) > 80
    # never observed: beside the ray and behind the hit
    assert _value_at(m, 1.0, 1.0) == -1
    assert _value_at(m, 3.0, 0.01) == -1


def test_rotated_pose_rays_follow_the_pose():
    m = LogOddsMapper(resolution=0.05)
    m.integrate(Pose2D(1.0, 1.0, np.pi / 2), _scan([1.52]))
    assert _value_at(m, 1.01, 2.52) > 50
    assert 0 <= _value_at(m, 1.01, 1.8) < 50
    assert _value_at(m, 2.5, 1.01) == -1


def test_growth_keeps_content_in_world():
    m = LogOddsMapper(resolution=0.05, initial_size_m=4.0)
    m.integrate(Pose2D(0.0, 0.0, 0.0), _scan([1.52]))
    before = {(x, 0.01): _value_at(m, x, 0.01) for x in (0.5, 1.0, 1.52)}
    shape0 = m.shape
    m.integrate(Pose2D(-6.0, 8.0, 0.0), _scan([10.02], angle_min=-0.3))
    m.integrate(Pose2D(5.0, -7.0, 0.0), _scan([1.0]))
    assert m.shape[0] > shape0[0] and m.shape[1] > shape0[1]
    for (x, y), v in before.items():
        assert _value_at(m, x, y) == v
    assert _value_at(m, 6.02, -6.99) > 50


def test_no_return_clears_to_cap_without_hit():
    m = LogOddsMapper(resolution=0.05, max_range=3.0)
    m.integrate(Pose2D(0.0, 0.0, 0.0), _scan([np.inf, 30.0, np.nan, 0.0], inc=0.5))
    g = m.to_occupancy_grid()
    assert (g.data[g.data >= 0] < 50).all()  # nothing occupied
    assert 0 <= _value_at(m, 2.9, 0.01) < 50  # inf beam cleared up to the cap
    assert _value_at(m, 3.2, 0.01) == -1
    # the NaN (angle 1.0) and 0.0 (angle 1.5) beams are errors: nothing along them
    assert _value_at(m, 2.0 * np.cos(1.0), 2.0 * np.sin(1.0)) == -1

    m2 = LogOddsMapper(resolution=0.05)  # no cap: no-return beams clear nothing
    m2.integrate(Pose2D(0.0, 0.0, 0.0), _scan([np.inf]))
    assert (m2.to_occupancy_grid().data == -1).all()


def test_clamped_and_deterministic():
    a, b = LogOddsMapper(), LogOddsMapper()
    s = _scan(np.full(200, 3.0), angle_min=-1.0)
    for _ in range(40):
        a.integrate(Pose2D(0.1, 0.2, 0.3), s)
        b.integrate(Pose2D(0.1, 0.2, 0.3), s)
    assert a.logodds.max() <= 4.0 and a.logodds.min() >= -4.0
    assert np.array_equal(a.to_occupancy_grid().data, b.to_occupancy_grid().data)
