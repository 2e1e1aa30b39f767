"""Cartographer's adapter without ROS (adapters/cartographer): the scan conversion against the
library's own reading of the same scan (the returns and misses its local SLAM made of it), the
sensor collator holding a scan until the odometry after it, the final trajectory, the map's
values, and the configuration: the library's Lua files, overrides, and the one-line errors for
a key it does not read, a wrong type, a missing file, what the contract cannot feed."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from original_adapters import import_adapter, needs_build_tools, needs_cartographer_packages
from scan_cases import scan_geometries, scan_ranges

pytestmark = [needs_build_tools, needs_cartographer_packages]


def _adapter() -> tuple[Any, Any]:
    return import_adapter("cartographer", "cartographer_bridge", "cartographer_node")


def _scan(ranges: np.ndarray | None, angle_min: float, inc: float, sec: int, nanosec: int = 0,
          range_min: float = 0.1, range_max: float = 10.0) -> Any:  # fmt: skip
    stamp = SimpleNamespace(sec=sec, nanosec=nanosec)
    return SimpleNamespace(
        header=SimpleNamespace(stamp=stamp), angle_min=angle_min, angle_increment=inc,
        time_increment=0.0, range_min=range_min, range_max=range_max, ranges=ranges,
    )  # fmt: skip


def _room(x: float, y: float, yaw: float, angles: np.ndarray) -> np.ndarray:
    """Ranges from (x, y, yaw) to the walls of a 10 m x 6 m room centred on the origin."""
    out = np.full(len(angles), np.inf)
    for nx, ny, d in ((1, 0, 5.0), (-1, 0, 5.0), (0, 1, 3.0), (0, -1, 3.0)):
        c, s = np.cos(yaw + angles), np.sin(yaw + angles)
        den = c * nx + s * ny
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(den > 1e-9, (d - (x * nx + y * ny)) / den, np.inf)
        out = np.minimum(out, t)
    return out.astype(np.float32)


@scan_geometries
def test_scan_conversion_matches_the_librarys_own_points(
    angle_min: float, inc: float, laser: tuple[float, float, float]
) -> None:
    """The first scan's local SLAM result (the trajectory starts at the identity) holds the
    library's reading of the scan: its returns within TRAJECTORY_BUILDER_2D's min/max range, the
    longer ones as misses at missing_data_ray_length. With a voxel filter finer than the points'
    spacing, they are the LaserScan convention's points, in the base frame."""
    bridge, node = _adapter()
    params = {
        "options.use_odometry": False,
        "TRAJECTORY_BUILDER_2D.voxel_filter_size": 1e-4,
        "TRAJECTORY_BUILDER_2D.min_range": 0.3,
        "TRAJECTORY_BUILDER_2D.max_range": 8.0,
        "TRAJECTORY_BUILDER_2D.missing_data_ray_length": 1.5,
        "laser_pose": list(laser),
    }
    slam, _ = node.build_slam(bridge, params)
    ranges = scan_ranges(0.05, 9.5)  # some below min_range
    ranges[7::31] = 10.0  # at range_max: kept (cartographer_ros: range_min <= r <= range_max)
    ranges[11::37] = 12.5  # beyond range_max
    poses = slam.add_scan(ranges, _scan(ranges, angle_min, inc, 100), list(laser))
    assert [p[:2] for p in poses] == [(100, 0)]
    assert poses[0][2:] == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
    returns, misses = slam.slam.last_range_data()

    r = ranges.astype(np.float64)
    a = angle_min + inc * np.arange(len(r))
    ok = (r >= 0.1) & (r <= 10.0)  # the LaserScan's own limits (NaN fails both)
    c, s = math.cos(laser[2]), math.sin(laser[2])
    ox, oy = laser[0], laser[1]
    rr = np.where(ok, r, 0.0)
    x, y = rr * np.cos(a), rr * np.sin(a)
    pts = np.stack([ox + c * x - s * y, oy + s * x + c * y], axis=1)
    hit = ok & (r >= 0.3) & (r <= 8.0)
    miss = ok & (r > 8.0)
    far = np.stack([ox + 1.5 * (c * np.cos(a) - s * np.sin(a)),
                    oy + 1.5 * (s * np.cos(a) + c * np.sin(a))], axis=1)  # fmt: skip

    def rows(m: np.ndarray) -> np.ndarray:
        k = np.round(m, 3)
        return m[np.lexsort((k[:, 1], k[:, 0]))]

    assert returns.shape == (int(hit.sum()), 2)  # the same beams are kept
    np.testing.assert_allclose(rows(returns), rows(pts[hit]), atol=2e-4)  # float32 points
    assert misses.shape == (int(miss.sum()), 2)
    np.testing.assert_allclose(rows(misses), rows(far[miss]), atol=2e-4)


def test_the_collator_holds_a_scan_until_the_odometry_after_it() -> None:
    """With odometry (cartographer_node's expected sensors "scan" and "odom"), the library
    processes a scan once odometry stamped after it has arrived; the pose goes out then, stamped
    with the scan's stamp. The last scan is handed over by finish (FinishTrajectory)."""
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, {})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    inc = float(a[1] - a[0])
    assert slam.add_odometry(100, 0, -2.0, 0.0, 0.0) == []
    first = slam.add_scan(
        _room(-2.0, 0.0, 0.0, a), _scan(None, -math.pi / 2, inc, 100, 0), [0, 0, 0]
    )
    assert first == []  # held: the odometry queue has nothing after it yet
    got = slam.add_odometry(100, 50_000_000, -1.99, 0.0, 0.0)
    assert [p[:2] for p in got] == [(100, 0)]
    for k in range(1, 20):
        x = -2.0 + 0.05 * k
        ns = k * 100_000_000
        sec, ns = 100 + ns // 1_000_000_000, ns % 1_000_000_000
        slam.add_odometry(sec, ns, x, 0.0, 0.0)
        scan = _scan(None, -math.pi / 2, inc, sec, ns)
        assert slam.add_scan(_room(x, 0.0, 0.0, a), scan, [0, 0, 0]) == []  # odometry at its stamp
        got = slam.add_odometry(sec, ns + 1_000_000, x + 0.0005, 0.0, 0.0)
        assert [p[:2] for p in got] == [(sec, ns)]
        assert got[0][2] == pytest.approx(x + 2.0, abs=0.05)  # the trajectory starts at 0
    slam.add_scan(_room(-0.95, 0.0, 0.0, a), _scan(None, -math.pi / 2, inc, 102, 0), [0, 0, 0])
    last = slam.finish()
    assert [p[:2] for p in last] == [(102, 0)]
    final = slam.final_trajectory()
    assert len(final) == 21 and [p[:2] for p in final][-1] == (102, 0)
    assert final[-1][2] == pytest.approx(1.05, abs=0.1)
    stats = dict(slam.slam.stats())
    assert stats["scans"] == 21 and stats["local_results"] == 21 and stats["nodes"] >= 5


def test_a_scan_the_library_never_sees_is_answered_at_once() -> None:
    """SensorBridge drops a scan not after the previous one (a log whose stamps go back) and one
    without points; the contract still wants its pose: the node's extrapolator gives it at once
    (here the last local pose: its stamp is before the extrapolator's newest)."""
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, {"options.use_odometry": False})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    inc = float(a[1] - a[0])
    room = _room(0.0, 0.0, 0.0, a)
    assert [p[:2] for p in slam.add_scan(room, _scan(None, a[0], inc, 100), [0, 0, 0])] == [
        (100, 0)
    ]
    assert [p[:2] for p in slam.add_scan(room, _scan(None, a[0], inc, 101), [0, 0, 0])] == [
        (101, 0)
    ]
    back = slam.add_scan(room, _scan(None, a[0], inc, 100, 500_000_000), [0, 0, 0])
    assert [p[:2] for p in back] == [(100, 500_000_000)]
    empty = np.full(181, np.inf, dtype=np.float32)
    assert [p[:2] for p in slam.add_scan(empty, _scan(None, a[0], inc, 102), [0, 0, 0])] == [
        (102, 0)
    ]
    stats = dict(slam.slam.stats())
    assert (stats["scans"], stats["local_results"], stats["extrapolated"]) == (4, 2, 2)


def test_the_map_is_occupancy_grid_nodes_painting_of_the_submaps() -> None:
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, {"options.use_odometry": False, "resolution": 0.05})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    inc = float(a[1] - a[0])
    for k in range(5):
        slam.add_scan(_room(0.0, 0.0, 0.0, a), _scan(None, -math.pi / 2, inc, 100 + k), [0, 0, 0])
    m = slam.map()
    res, ox, oy, data = m["resolution"], m["origin_x"], m["origin_y"], m["data"]
    assert res == 0.05 and data.dtype == np.int8
    assert data.min() == -1 and 0 <= np.max(data) <= 100  # unobserved -1, else 0..100

    def cell(x: float, y: float) -> int:
        return int(data[int(math.floor((y - oy) / res)), int(math.floor((x - ox) / res))])

    def wall(x: float, y: float) -> int:  # the most occupied of the cells beside a hit point
        return max(cell(x + dx, y + dy) for dx in (-res, 0, res) for dy in (-res, 0, res))

    for y in (-2.0, -1.0, 0.0, 1.0, 2.0):
        assert wall(5.0, y) > 50, y  # the wall at x = 5 m (rows from the bottom)
        assert 0 <= cell(2.5, y) < 50, y  # free before it
    assert wall(0.0, 3.0) > 50 and wall(0.0, -3.0) > 50  # the side walls
    # the painting covers the submap's observed cells: nothing behind the laser (it looks along
    # +x over 180 degrees), some unobserved cells round the edge of the submap's texture
    assert -0.5 < ox < 0.0 and (data == -1).any()


def test_configuration_errors_are_one_line_and_name_the_key(tmp_path: Path) -> None:
    bridge, node = _adapter()

    def error(params: dict[str, Any]) -> str:
        with pytest.raises(node.ConfigError) as e:
            node.build_slam(bridge, params)
        assert "\n" not in str(e.value)
        return str(e.value)

    assert error({"TRAJECTORY_BUILDER_2D.min_rang": 0.3}) == (
        "slam_bench_2d.lua: parameter 'TRAJECTORY_BUILDER_2D.min_rang': "
        "not a key of the configuration"
    )
    assert error({"POSE_GRAPH.constraint_builder.foo.bar": 1}).endswith(
        "parameter 'POSE_GRAPH.constraint_builder.foo.bar': not a key of the configuration"
    )
    assert error({"TRAJECTORY_BUILDER_2D.max_range": "far"}) == (
        "slam_bench_2d.lua: parameter 'TRAJECTORY_BUILDER_2D.max_range': far is a string, "
        "the configuration's 30.0 a number"
    )
    assert error({"options.use_nav_sat": True}).startswith(
        "slam_bench_2d.lua: Check failed: !nav_sat && !landmarks slam_bench has no NavSatFix"
    )
    assert error({"TRAJECTORY_BUILDER_2D.use_imu_data": True}).endswith(
        "slam_bench has no IMU: TRAJECTORY_BUILDER_2D.use_imu_data must be false"
    )
    assert error({"resolutoin": 0.1}).startswith(
        "parameter 'resolutoin': not a parameter of this adapter (did you mean 'resolution'?)"
    )
    assert (
        error({"configuration_basename": "nope.lua"}) == "nope.lua: File 'nope.lua' was not found."
    )
    # A file of one's own: a key cartographer_node never reads is the library's own error.
    own = tmp_path / "mine.lua"
    text = (node.CONFIG_DIR / node.BASENAME).read_text()
    own.write_text(
        text.replace("use_odometry = true,", "use_odometry = true,\n  use_odometri = 1,")
    )
    params = {"configuration_directory": str(tmp_path), "configuration_basename": "mine.lua"}
    assert error(params) == (
        "mine.lua: Check failed: 1 == reference_counts_.count(key) (1 vs. 0) "
        "Key 'use_odometri' was used the wrong number of times."
    )
    own.write_text("options = {")
    assert error(params).startswith("mine.lua: Check failed: status == 0 (3 vs. 0) ")
    # and a good one of one's own, with overrides of its keys, builds
    own.write_text(text)
    slam, notes = node.build_slam(bridge, {**params, "POSE_GRAPH.optimize_every_n_nodes": 20})
    assert slam.slam.use_odometry and "POSE_GRAPH.optimize_every_n_nodes': 20" in notes[0]
