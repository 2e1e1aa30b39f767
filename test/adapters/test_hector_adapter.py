"""Hector SLAM's adapter without ROS (adapters/hector): the scan conversion against the
library's own reading of the same scan (its data container, and the cells its map update marks),
hector_mapping's parameters (names, launch-file values, types, a name it does not have) and the
map's values."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from original_adapters import import_adapter, needs_build_tools
from scan_cases import scan_geometries, scan_ranges

pytestmark = needs_build_tools


def _adapter() -> tuple[Any, Any]:
    return import_adapter("hector", "hector_bridge", "hector_node")


def _ours(ranges: np.ndarray, angle_min: float, inc: float, rmin: float, rmax: float,
          laser: tuple[float, float, float]) -> np.ndarray:  # fmt: skip
    """The LaserScan convention with hector_mapping's filters (laser_geometry's 30 m cutoff,
    laser_min_dist 0.4 m, the points less than 0.71 m behind the laser), in the base frame."""
    a = angle_min + inc * np.arange(len(ranges))
    ok = np.isfinite(ranges) & (ranges >= rmin) & (ranges < min(30.0, rmax))
    x, y = ranges * np.cos(a), ranges * np.sin(a)
    d2 = x * x + y * y
    ok &= (d2 > 0.4**2) & (d2 < 30.0**2) & ~((x < 0) & (d2 < 0.5))
    c, s = math.cos(laser[2]), math.sin(laser[2])
    return np.stack([laser[0] + c * x[ok] - s * y[ok], laser[1] + s * x[ok] + c * y[ok]], axis=1)


@scan_geometries
def test_scan_conversion_matches_the_librarys_own_points(
    angle_min: float, inc: float, laser: tuple[float, float, float]
) -> None:
    bridge, node = _adapter()
    ranges = scan_ranges(0.2, 9.0)  # some within laser_min_dist
    ranges[7::31] = 10.0  # at range_max: no return
    ranges[11::37] = 12.5  # beyond range_max
    params = node.hector_params(bridge, {})
    theirs = bridge.scan_points(ranges, angle_min, inc, 0.1, 10.0, list(laser), params)
    ours = _ours(ranges.astype(np.float64), angle_min, inc, 0.1, 10.0, laser)
    assert theirs.shape == ours.shape  # the same beams are kept
    np.testing.assert_allclose(theirs, ours, atol=2e-5)  # float32 points, as laser_geometry's


def test_parameters_are_hector_mappings_with_the_launch_files_values() -> None:
    bridge, node = _adapter()
    p = node.hector_params(bridge, {"map_size": 512, "update_factor_free": 0.45})
    assert (p.map_size, p.update_factor_free) == (512, 0.45)
    assert (p.map_resolution, p.map_multi_res_levels, p.map_update_angle_thresh) == (
        0.05,
        2,
        0.06,
    )  # mapping_default.launch, not the node's 0.025, 3, 0.9
    with pytest.raises(node.ConfigError) as e:
        node.hector_params(bridge, {"map_resoluton": 0.1})
    assert str(e.value).startswith(
        "parameter 'map_resoluton': not a parameter of this adapter "
        "(did you mean 'map_resolution'?)"
    )
    with pytest.raises(node.ConfigError, match=r"^parameter 'map_size': 'big' is not an integer$"):
        node.hector_params(bridge, {"map_size": "big"})
    with pytest.raises(node.ConfigError, match=r"^parameter 'map_resolution': 0.0 \(a cell size"):
        node.hector_params(bridge, {"map_resolution": 0.0})


def test_the_map_marks_the_scan_where_the_convention_puts_it_and_follows_ros() -> None:
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, {"map_size": 256})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    ranges = np.minimum(2.025 / np.maximum(np.cos(a), 1e-6), 9.0).astype(np.float32)  # a wall
    laser = [0.275, 0.0, 0.0]  # at x = 2.3 m in the base frame: a cell's centre
    pose = slam.process(ranges, a[0], a[1] - a[0], 0.1, 30.0, laser)
    assert pose == pytest.approx((0.0, 0.0, 0.0))  # the first scan is the map's origin
    m = slam.map()
    res, ox, oy, data = m["resolution"], m["origin_x"], m["origin_y"], m["data"]
    assert set(np.unique(data)) <= {-1, 0, 100}  # free 0, occupied 100, else -1 (publishMap)

    def cell(x: float, y: float) -> int:
        return int(data[int(math.floor((y - oy) / res)), int(math.floor((x - ox) / res))])

    assert res == pytest.approx(0.05)
    for y in (-1.0, -0.5, 0.0, 0.5, 1.0):
        assert cell(2.3, y) == 100, y  # the wall, where the LaserScan convention puts it
        assert cell(1.2, y) == 0, y  # free between
    # cropped to what the scan updated: from the laser's cell to the wall's
    assert (ox, ox + data.shape[1] * res) == pytest.approx((0.275, 2.325), abs=1e-5)
