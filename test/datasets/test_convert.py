"""Converter: every scan and pose survives IN -> MCAP -> open_sequence, in the same order."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from slam_bench.cli.main import main
from slam_bench.core.types import LaserScan, OdomSample, Pose2D, Sequence
from slam_bench.datasets.convert import convert_to_bag, convert_to_mcap
from slam_bench.datasets.open import open_sequence
from slam_bench.datasets.stata_bag import write_stata_bag


def assert_same_events(a: Sequence, b: Sequence) -> None:
    ea, eb = list(a.events()), list(b.events())
    assert len(ea) == len(eb) and len(ea) > 0
    for x, y in zip(ea, eb):
        assert type(x) is type(y)
        assert x.stamp == pytest.approx(y.stamp, rel=0, abs=1e-6)
        if isinstance(x, LaserScan):
            assert isinstance(y, LaserScan)
            np.testing.assert_array_equal(x.ranges, y.ranges)
            assert (y.angle_min, y.angle_increment, y.range_min, y.range_max) == pytest.approx(
                (x.angle_min, x.angle_increment, x.range_min, x.range_max), rel=1e-6
            )
        else:
            assert isinstance(x, OdomSample) and isinstance(y, OdomSample)
            assert (y.x, y.y) == pytest.approx((x.x, x.y), rel=0, abs=1e-12)
            assert math.isclose(x.yaw, y.yaw, abs_tol=1e-12)


def test_round_trip_stata_like_bag(tmp_path: Path) -> None:
    events: list[LaserScan | OdomSample] = []
    for i in range(30):
        t = 1_300_000_000.0 + 0.1 * i
        events.append(OdomSample(t, 0.1 * i, -0.05 * i, 0.2 * i - 2.0))
        r = np.linspace(0.5, 20.0, 1040, dtype=np.float32) + i
        r[5] = np.nan
        events.append(LaserScan(t + 0.02, r, -2.2689, 0.004363, 0.023, 60.0, "base_laser_link"))
    src = tmp_path / "stata.bag"
    write_stata_bag(src, events, Pose2D(0.275, 0.0, 0.01))
    a = open_sequence(src, preset="mit_stata")
    rep = convert_to_mcap(a, tmp_path / "out")
    assert (rep.scans, rep.odometry) == (30, 30)
    b = open_sequence(tmp_path / "out")
    assert b.meta.format == "ros2bag"
    assert_same_events(a, b)
    assert (b.laser_pose.x, b.laser_pose.y, b.laser_pose.yaw) == pytest.approx(
        (0.275, 0.0, 0.01), abs=1e-12
    )
    assert next(iter(b.scans())).frame_id == "laser"
    assert (tmp_path / "out" / "out.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    # the ROS 2 /tf carries the same odometry (tf2_msgs/msg/TFMessage chain odom -> base_link)
    via_tf = open_sequence(tmp_path / "out", odom_frame="odom", base_frame="base_link")
    assert any("odometry from tf odom -> base_link" in n for n in via_tf.meta.notes)
    assert_same_events(b, via_tf)
    # a bare storage file is recognised by content whatever its name
    bare = tmp_path / "copy.bin"
    bare.write_bytes((tmp_path / "out" / "out.mcap").read_bytes())
    assert_same_events(b, open_sequence(bare))
    # sqlite3 storage reads the same
    convert_to_bag(a, tmp_path / "sq", storage="sqlite3")
    sq = open_sequence(tmp_path / "sq")
    assert (tmp_path / "sq" / "sq.db3").read_bytes()[:16] == b"SQLite format 3\x00"
    assert_same_events(a, sq)


def test_round_trip_intel_raw_part_keeps_log_order(datasets_dir: Path, tmp_path: Path) -> None:
    a = open_sequence(datasets_dir / "intel-raw-part")
    rep = convert_to_mcap(a, tmp_path / "intel")
    assert (rep.scans, rep.odometry, rep.stamps_back_in_time) == (5505, 5505, 265)
    assert_same_events(a, open_sequence(tmp_path / "intel"))


def test_round_trip_ccny_and_reference(datasets_dir: Path, tmp_path: Path) -> None:
    a = open_sequence(datasets_dir / "ccny-demo")
    assert convert_to_mcap(a, tmp_path / "ccny").scans == 360
    assert_same_events(a, open_sequence(tmp_path / "ccny"))
    intel = open_sequence(datasets_dir / "intel")
    assert convert_to_mcap(intel, tmp_path / "intel").reference_poses == 910
    back = open_sequence(tmp_path / "intel").reference
    assert back is not None and intel.reference is not None
    np.testing.assert_allclose(back.stamps, intel.reference.stamps, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(back.xy, intel.reference.xy)
    np.testing.assert_allclose(back.yaw, intel.reference.yaw, atol=1e-12)


def test_cli_convert(datasets_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "museum"
    src = datasets_dir / "deutsches-museum-tiny"
    assert main(["convert", str(src), str(out)]) == 0
    assert "222 scans" in capsys.readouterr().out
    assert sum(1 for _ in open_sequence(out).scans()) == 222
    assert main(["convert", str(src), str(out)]) == 2  # exists already: one line, exit 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err
    assert main(["convert", str(tmp_path / "missing.bag"), str(tmp_path / "x")]) == 2
    assert "missing.bag" in capsys.readouterr().err
