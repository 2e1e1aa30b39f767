"""The MRPT adapter without ROS (adapters/mrpt): the scan conversion against MRPT's own reading
of the same scan, the odometry at a scan's stamp, and INI overrides that MRPT must read."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mrpt_adapter import import_adapter, needs_mrpt
from scan_cases import scan_geometries, scan_ranges

pytestmark = needs_mrpt


def _ours(
    ranges: np.ndarray,
    angle_min: float,
    inc: float,
    rmin: float,
    rmax: float,
    laser: tuple[float, float, float],
) -> np.ndarray:
    """Valid returns as points in the base frame, by the LaserScan convention."""
    a = angle_min + inc * np.arange(len(ranges))
    ok = np.isfinite(ranges) & (ranges >= rmin) & (ranges < rmax)
    x, y = ranges[ok] * np.cos(a[ok]), ranges[ok] * np.sin(a[ok])
    c, s = math.cos(laser[2]), math.sin(laser[2])
    return np.stack([laser[0] + c * x - s * y, laser[1] + s * x + c * y], axis=1)


@scan_geometries
def test_scan_conversion_matches_mrpts_own_points(
    angle_min: float, inc: float, laser: tuple[float, float, float]
) -> None:
    bridge, _ = import_adapter()
    ranges = scan_ranges()
    ranges[7::31] = 10.0  # at range_max: no return
    ranges[11::37] = 12.5  # beyond range_max
    mrpt_pts = bridge.scan_points(ranges, angle_min, inc, 0.1, 10.0, list(laser))
    ours = _ours(ranges.astype(np.float64), angle_min, inc, 0.1, 10.0, laser)
    assert mrpt_pts.shape == ours.shape  # the same beams are valid
    np.testing.assert_allclose(mrpt_pts, ours, atol=2e-5)  # float32 in MRPT's points map


def test_odometry_is_interpolated_at_the_scan_stamp_in_log_order() -> None:
    _, node = import_adapter()
    buf = node.OdometryBuffer()
    buf.add(10.0, 0.0, 0.0, 3.1)
    buf.add(11.0, 1.0, 2.0, -3.1)  # the heading wraps through pi
    x, y, yaw = buf.at(10.5)
    assert (x, y) == pytest.approx((0.5, 1.0))
    assert abs(math.remainder(yaw - math.pi, 2 * math.pi)) < 1e-9
    # stamps go back (intel-raw-part): the samples logged since then are the ones used
    buf.add(5.0, 7.0, 0.0, 0.0)
    buf.add(6.0, 8.0, 0.0, 0.0)
    assert buf.at(5.5)[:2] == pytest.approx((7.5, 0.0))
    assert buf.at(99.0)[:2] == pytest.approx((8.0, 0.0))  # beyond the newest: the newest
    # a scan at 6.5 has to wait for odometry at or after its stamp (it came on another topic)
    assert buf.covers(6.0) and not buf.covers(6.5)
    assert not node.OdometryBuffer().covers(0.0)


def test_an_override_of_a_key_mrpt_does_not_read_is_a_one_line_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    bridge, node = import_adapter()
    monkeypatch.chdir(tmp_path)  # the node writes the effective INI into its working folder
    with pytest.raises(node.ConfigError) as e:
        node.build_slam(bridge, "icp", {"ini.ICP.maxIteratons": 5})
    assert str(e.value) == (
        "ini.ICP.maxIteratons: MRPT's CMetricMapBuilderICP does not read "
        "key 'maxIteratons' in section [ICP] (did you mean 'maxIterations'?)"
    )
    with pytest.raises(node.ConfigError, match=r"no such file"):
        node.build_slam(bridge, "rbpf", {"ini_file": "rbpf-slam/no-such.ini"})
    # a key MRPT does read is taken, and is in the INI MRPT was given
    slam, warnings = node.build_slam(bridge, "icp", {"ini.ICP.maxIterations": 7})
    assert "maxIterations=7" in (tmp_path / node.EFFECTIVE_INI).read_text().replace(" ", "")
    assert any("onlyClosestCorrespondences" in w for w in warnings)  # shipped, unread by 2.5


def test_grid_values_follow_ros_conventions(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """MRPT's grid stores P(free); the OccupancyGrid gets occupancy in percent, -1 unknown."""
    bridge, node = import_adapter()
    monkeypatch.chdir(tmp_path)
    slam, _ = node.build_slam(bridge, "rbpf", {"verbosity": "ERROR"})
    ranges = np.full(181, 3.0, dtype=np.float32)  # a wall 3 m ahead across 180 deg
    slam.process(
        100.0, ranges, -math.pi / 2, math.pi / 180, 0.1, 30.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    )
    m = slam.map()
    res, ox, oy, data = m["resolution"], m["origin_x"], m["origin_y"], m["data"]

    def cell(x: float, y: float) -> int:
        return int(data[int((y - oy) / res), int((x - ox) / res)])

    # one scan with the shipped Intel INI (maxOccupancyUpdateCertainty 0.54) moves a cell a
    # little way from 50 %
    assert 0 <= cell(1.5, 0.0) < 50  # free, between the laser and the wall
    assert cell(3.0 + res / 2, 0.0) > 50  # the wall
    assert cell(-5.0, -5.0) == -1  # never seen
