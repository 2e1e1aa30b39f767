"""slam-constructor's adapter without ROS (adapters/slam_constructor): the scan conversion
against the library's own reading of the same scan, the laser's offset, the original's
properties (file, includes, overrides it must read, values it refuses), seeds and the grid."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from original_adapters import import_adapter, needs_build_tools
from scan_cases import scan_geometries, scan_ranges

pytestmark = needs_build_tools


def _adapter() -> tuple[Any, Any]:
    return import_adapter("slam_constructor", "slam_constructor_bridge", "slam_constructor_node")


def _ours(ranges: np.ndarray, angle_min: float, inc: float, rmin: float, rmax: float,
          laser: tuple[float, float, float]) -> np.ndarray:  # fmt: skip
    """By the LaserScan convention: returns below range_max occupied, no-returns (at or beyond
    range_max, inf) free at range_max, NaN and short beams dropped; base frame, + occupied."""
    a = angle_min + inc * np.arange(len(ranges))
    keep = ~np.isnan(ranges) & (ranges >= rmin)
    occ = keep & (ranges < rmax)
    r = np.where(occ, ranges, rmax)[keep]
    x, y = r * np.cos(a[keep]), r * np.sin(a[keep])
    c, s = math.cos(laser[2]), math.sin(laser[2])
    return np.stack(
        [laser[0] + c * x - s * y, laser[1] + s * x + c * y, occ[keep].astype(float)], axis=1
    )


@scan_geometries
def test_scan_conversion_matches_the_librarys_own_points(
    angle_min: float, inc: float, laser: tuple[float, float, float]
) -> None:
    bridge, _ = _adapter()
    ranges = scan_ranges()
    ranges[7::31] = 10.0  # at range_max: no return
    ranges[11::37] = 12.5  # beyond range_max
    theirs = bridge.scan_points(ranges, angle_min, inc, 0.1, 10.0, list(laser))
    ours = _ours(ranges.astype(np.float64), angle_min, inc, 0.1, 10.0, laser)
    assert theirs.shape == ours.shape  # the same beams are kept
    np.testing.assert_allclose(theirs, ours, atol=1e-5)  # float32 ranges
    # in/lscan2D/skip_exceeding_vals: the no-returns are dropped instead
    skipped = bridge.scan_points(ranges, angle_min, inc, 0.1, 10.0, list(laser), True)
    np.testing.assert_allclose(skipped, ours[ours[:, 2] == 1.0], atol=1e-5)


def test_the_pose_is_the_bases_though_the_original_tracks_the_laser() -> None:
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, "tiny", {"seed": 1})
    ranges = np.full(181, 3.0, dtype=np.float32)
    laser = [0.275, 0.1, 0.0]
    # The original's node starts from a zero odometry pose, so its map frame is the odometry's:
    # the first scan's pose is the base's odometry pose (the laser is 0.275 m ahead of it).
    pose = slam.process(ranges, -math.pi / 2, math.pi / 180, 0.1, 30.0, laser, (2.0, 1.0, 0.5))
    assert pose == pytest.approx((2.0, 1.0, 0.5))
    pose = slam.process(ranges, -math.pi / 2, math.pi / 180, 0.1, 30.0, laser, (2.0, 1.0, 0.5))
    assert pose == pytest.approx((2.0, 1.0, 0.5), abs=0.05)  # the same scan matches in place


def test_properties_come_from_the_originals_files_and_overrides_it_reads() -> None:
    bridge, node = _adapter()
    slam, notes = node.build_slam(bridge, "viny", {"seed": 3, "properties.slam.mapping.blur": 0.2})
    assert "slam/mapping/blur" in slam.read_keys()
    assert any(
        "'slam/scmtch/MC/seed': '3'" in n and "'slam/mapping/blur': '0.2'" in n for n in notes
    )
    # tiny_slam_base.properties sets a property its ROS node does not read (it reads
    # in/lscan2D/skip_exceeding_vals): listed, not an error
    _, notes = node.build_slam(bridge, "tiny", {})
    assert any("not read by slam-constructor: ros/skip_exceeding_lsr_vals" in n for n in notes)


def test_bad_configuration_is_a_one_line_error(tmp_path: Path) -> None:
    bridge, node = _adapter()
    with pytest.raises(node.ConfigError) as e:
        node.build_slam(bridge, "tiny", {"properties.slam.scmtch.MC.atempts_limit": 5})
    assert str(e.value) == (
        "properties.slam.scmtch.MC.atempts_limit: slam-constructor does not read property "
        "'slam/scmtch/MC/atempts_limit' with tiny_slam_base.properties "
        "(did you mean 'slam/scmtch/MC/attempts_limit'?)"
    )
    with pytest.raises(node.ConfigError, match=r"^tiny_slam_base.properties: slam-constructor "
                       r"refused the configuration: Unknown scan matcher type: HCC$"):  # fmt: skip
        node.build_slam(bridge, "tiny", {"properties.slam.scmtch.type": "HCC"})
    with pytest.raises(
        node.ConfigError, match=r"property slam/mapping/blur='wide' is not a number"
    ):
        node.build_slam(bridge, "tiny", {"properties.slam.mapping.blur": "wide"})
    with pytest.raises(node.ConfigError, match=r"^config_file 'nope.properties': no such file"):
        node.build_slam(bridge, "tiny", {"config_file": "nope.properties"})
    mine = tmp_path / "mine.properties"
    mine.write_text("slam/mapping/blur=0.1\n<./missing.properties>\n")
    with pytest.raises(node.ConfigError, match=r"mine.properties:2: included file "):
        node.build_slam(bridge, "tiny", {"config_file": str(mine)})
    with pytest.raises(node.ConfigError, match=r"^parameter 'config_fle': not a parameter of "
                       r"this adapter \(did you mean 'config_file'\?\)"):  # fmt: skip
        node.build_slam(bridge, "tiny", {"config_fle": "x"})


def _poses(bridge: Any, node: Any, seed: int) -> list[tuple[float, float, float]]:
    slam, _ = node.build_slam(bridge, "tiny", {"seed": seed})
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    out = []
    for i in range(6):  # a corridor wall 2 m to the left, 1 m to the right, the base moving on
        ranges = np.minimum(2.0 / np.maximum(np.sin(a), 1e-6), 30.0)
        ranges = np.where(a < 0, np.minimum(1.0 / np.maximum(-np.sin(a), 1e-6), 30.0), ranges)
        out.append(slam.process(ranges.astype(np.float32), a[0], a[1] - a[0], 0.1, 30.0,
                                [0.0, 0.0, 0.0], (0.05 * i, 0.0, 0.0)))  # fmt: skip
    return out


def test_the_seed_makes_the_monte_carlo_matcher_repeatable() -> None:
    bridge, node = _adapter()
    assert _poses(bridge, node, 5) == _poses(bridge, node, 5)


def test_grid_values_follow_ros_conventions() -> None:
    bridge, node = _adapter()
    slam, _ = node.build_slam(bridge, "tiny", {"seed": 1})
    ranges = np.full(181, 3.0, dtype=np.float32)  # a wall 3 m ahead across 180 deg
    slam.process(ranges, -math.pi / 2, math.pi / 180, 0.1, 30.0, [0.0, 0.0, 0.0], (0, 0, 0))
    m = slam.map()
    res, ox, oy, data = m["resolution"], m["origin_x"], m["origin_y"], m["data"]

    def cell(x: float, y: float) -> int:
        return int(data[int((y - oy) / res), int((x - ox) / res)])

    assert res == pytest.approx(0.1)  # tiny_slam_base.properties: slam/map/meters_per_cell
    assert 0 <= cell(1.5, 0.0) < 50  # free, between the laser and the wall
    assert cell(3.0 + res / 2, 0.0) > 50  # the wall
    assert cell(-5.0, -5.0) == -1  # never seen
