"""GMapping's adapter without ROS (adapters/gmapping): the scan conversion against the library's
own reading of the same scan, slam_gmapping's parameters (names, defaults, types, a name it
does not have), seeds and the map's values."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from original_adapters import import_adapter, needs_build_tools
from scan_cases import scan_geometries, scan_ranges

pytestmark = needs_build_tools


def _adapter() -> tuple[Any, Any]:
    return import_adapter("gmapping", "gmapping_bridge", "gmapping_node")


@scan_geometries
def test_scan_conversion_matches_the_librarys_own_points(
    angle_min: float, inc: float, laser: tuple[float, float, float]
) -> None:
    bridge, _ = _adapter()
    ranges = scan_ranges()  # its 0.02 m beams (below range_min): slam_gmapping makes them range_max
    ranges[7::31] = 10.0  # at range_max: no return
    ranges[11::37] = 12.5  # beyond range_max
    ranges[13::41] = 9.995  # within slam_gmapping's maxRange margin (range_max - 0.01)
    theirs = bridge.scan_points(ranges, angle_min, inc, 0.1, 10.0, list(laser))
    # The LaserScan convention, except for the angle: openslam_gmapping's RangeSensor puts beam
    # i of n at -n/2 * |inc| + i * |inc| about the scan's middle, half an increment clockwise of
    # the scan's own beam angle (what the filter matches with; slam_gmapping's map uses the
    # scan's angles). Whichever way the beams turn, the reading is the same points.
    r = ranges.astype(np.float64)
    a = angle_min + inc * np.arange(len(r)) - abs(inc) / 2
    ok = np.isfinite(r) & (r >= 0.1) & (r < 10.0 - 0.01)
    if inc < 0:  # slam_gmapping reverses the beams; the library then reads them in that order
        a, r, ok = a[::-1], r[::-1], ok[::-1]
    x, y = r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])
    c, s = math.cos(laser[2]), math.sin(laser[2])
    ours = np.stack([laser[0] + c * x - s * y, laser[1] + s * x + c * y], axis=1)
    assert theirs.shape == ours.shape  # the same beams are kept
    np.testing.assert_allclose(theirs, ours, atol=1e-5)  # float32 ranges


def test_parameters_are_slam_gmappings_with_its_defaults() -> None:
    bridge, node = _adapter()
    p = node.gmapping_params(bridge, {"seed": 4, "particles": 12, "srr": 0.2})
    assert (p.particles, p.srr, p.seed) == (12, 0.2, 4)
    assert (p.linearUpdate, p.angularUpdate, p.temporalUpdate) == (1.0, 0.5, -1.0)
    assert (p.delta, p.occ_thresh, p.maxRange) == (0.05, 0.25, -1.0)  # -1: from the first scan
    with pytest.raises(node.ConfigError) as e:
        node.gmapping_params(bridge, {"partcles": 12})
    assert str(e.value).startswith(
        "parameter 'partcles': not a parameter of this adapter (did you mean 'particles'?)"
    )
    with pytest.raises(
        node.ConfigError, match=r"^parameter 'particles': 'many' is not an integer$"
    ):
        node.gmapping_params(bridge, {"particles": "many"})
    with pytest.raises(node.ConfigError, match=r"^parameter 'sigma': 'wide' is not a number$"):
        node.gmapping_params(bridge, {"sigma": "wide"})
    with pytest.raises(node.ConfigError, match=r"^parameter 'throttle_scans': 0"):
        node.build_slam(bridge, {"throttle_scans": 0})


def _run(bridge: Any, node: Any, seed: int) -> list[tuple[float, float, float]]:
    slam, _ = node.build_slam(bridge, {"seed": seed, "particles": 5})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    out = []
    for i in range(12):  # a corridor: walls 2 m left and 1 m right, the base moving on
        left = np.where(a > 0.05, 2.0 / np.maximum(np.sin(a), 1e-6), 30.0)
        right = np.where(a < -0.05, 1.0 / np.maximum(-np.sin(a), 1e-6), 30.0)
        ranges = np.minimum(np.minimum(left, right), 29.0).astype(np.float32)
        odom = (0.25 * i, 0.0, 0.0)
        out.append(slam.process(0.1 * i, ranges, a[0], a[1] - a[0], 0.1, 30.0, [0, 0, 0], odom))
    return out


def test_the_seed_makes_the_filter_repeatable_and_the_pose_follows_the_base() -> None:
    bridge, node = _adapter()
    first = _run(bridge, node, 5)
    assert first == _run(bridge, node, 5)
    assert first[0] == pytest.approx((0.0, 0.0, 0.0))
    assert first[-1][0] == pytest.approx(2.75, abs=0.3)  # along the corridor


def test_map_values_are_slam_gmappings() -> None:
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, {"seed": 1})
    assert slam.map() is None  # before the first scan
    ranges = np.full(181, 3.0, dtype=np.float32)  # a wall 3 m ahead across 180 deg
    slam.process(0.0, ranges, -math.pi / 2, math.pi / 180, 0.1, 30.0, [0, 0, 0], (0, 0, 0))
    m = slam.map()
    res, ox, oy, data = m["resolution"], m["origin_x"], m["origin_y"], m["data"]
    assert set(np.unique(data)) <= {-1, 0, 100}  # thresholded at occ_thresh, as slam_gmapping

    def cell(x: float, y: float) -> int:
        return int(data[int(round((y - oy) / res)), int(round((x - ox) / res))])

    assert res == 0.05
    assert cell(1.5, 0.0) == 0  # free
    assert cell(3.0, 0.0) == 100  # the wall
    assert data.shape[0] * data.shape[1] < 200 * 200  # cropped to what a scan observed
