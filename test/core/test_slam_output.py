"""core/slam_output.py: what is checked in every message a SLAM sends, and how the reason
names the topic and the field (the e2e side: test/e2e/test_slam_output_faults_e2e.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_bench.core.slam_output import (
    check_cells,
    check_grid,
    check_input_counts,
    check_pose,
)
from slam_bench.errors import RunError, SlamOutputError

UNIT = (0.0, 0.0, math.sin(0.3), math.cos(0.3))


def test_a_pose_must_be_finite_a_rotation_and_not_in_the_odometry_frame() -> None:
    check_pose("/slam/pose", "pose", 1.0, -2.0, UNIT, "map", ("odom", "base_link"))
    check_pose("/slam/pose", "pose", 1.0, -2.0, (0, 0, 0, 1.004), "", ("odom",))  # tf2 slack
    check_pose("/slam/pose", "pose", 1.0, -2.0, UNIT, "world", ("odom",))  # another map name
    cases = [
        ((1.0, math.inf, UNIT, "map"), "the SLAM's /p: pose.position.y is inf"),
        ((math.nan, 0.0, UNIT, "map"), "the SLAM's /p: pose.position.x is nan"),
        ((0.0, 0.0, (0, 0, 0, 1.1), "map"), "pose.orientation (0, 0, 0, 1.1) is not a unit"),
        ((0.0, 0.0, (0, 0, math.nan, 1), "map"), "pose.orientation (0, 0, nan, 1) is not"),
        ((0.0, 0.0, UNIT, "/odom"), "pose frame_id is '/odom', not the map frame"),
        ((0.0, 0.0, UNIT, "base_link"), "pose frame_id is 'base_link'"),
    ]
    for (x, y, q, frame), words in cases:
        with pytest.raises(SlamOutputError) as info:
            check_pose("/p", "pose", x, y, q, frame, ("odom", "base_link"))
        assert words in str(info.value) and isinstance(info.value, RunError)
    with pytest.raises(SlamOutputError, match=r"transforms\[2\]\.transform\.rotation"):
        check_pose("/tf", "transforms[2].transform", 0, 0, (0, 0, 0, 0), parts=("t", "rotation"))


def test_a_map_header_is_checked_before_its_cells() -> None:
    origin = (-1.0, 2.0, (0.0, 0.0, 0.0, 1.0))
    check_grid("/map", 40, 30, 1200, 0.05, origin, 1200)
    with pytest.raises(SlamOutputError, match="beyond limits.max_map_mb"):
        check_grid("/map", 40, 30, 1200, 0.05, origin, 1199)
    with pytest.raises(SlamOutputError, match="beyond limits.max_map_mb"):  # data alone too big
        check_grid("/map", 1, 1, 10**9, 0.05, origin, 10**6)
    with pytest.raises(SlamOutputError, match="data has 1199 cells, .* = 40 x 30 = 1200"):
        check_grid("/map", 40, 30, 1199, 0.05, origin, None)
    for res in (0.0, -0.05, math.nan, math.inf):
        with pytest.raises(SlamOutputError, match="info.resolution is"):
            check_grid("/map", 40, 30, 1200, res, origin, None)
    with pytest.raises(SlamOutputError, match=r"info\.origin\.position\.x is nan"):
        check_grid("/map", 40, 30, 1200, 0.05, (math.nan, 0.0, origin[2]), None)


def test_cells_are_unknown_or_a_percentage() -> None:
    check_cells("/map", np.array([-1, 0, 50, 100], np.int8))
    check_cells("/map", np.zeros(0, np.int8))
    for bad in (101, -2, 127, -128):
        with pytest.raises(SlamOutputError, match=f"data holds {bad} "):
            check_cells("/map", np.array([0, bad, -1], np.int8))


def test_input_counts_are_counts() -> None:
    assert check_input_counts("/in", {"scans_received": 3, "reliability": "x"})["scans_received"]
    for counts, words in (
        ([1, 2], "not a JSON object"),
        (None, "not a JSON object"),
        ({"scans_received": True}, "scans_received is True, not a count"),
        ({"odom_received": -1}, "odom_received is -1"),
        ({"odom_received": 2.5}, "odom_received is 2.5"),
    ):
        with pytest.raises(SlamOutputError) as info:
            check_input_counts("/in", counts)
        assert str(info.value).startswith("the SLAM's /in: ") and words in str(info.value)
