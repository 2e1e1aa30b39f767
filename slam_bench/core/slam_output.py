"""Checks of what the SLAM under test sends, before the harness uses it (poses, map->odom
transforms, maps, the final trajectory, a built-in's input counts): a malformed message is a
failed run whose reason says "the SLAM's TOPIC: FIELD ...", never a numpy traceback that blames
a harness process, nor NaN written into the results.

They run on the recorder's and the player's hot paths (every pose, every map), so each is a
handful of float comparisons, or for a map its size and a vectorised min/max over its cells.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any, cast

import numpy as np

from slam_bench.errors import SlamOutputError
from slam_bench.protocol import SlamInput

# |qx²+qy²+qz²+qw² - 1| above this is not a rotation (tf2's normalisation tolerance): the yaw
# read from it would be wrong.
QUATERNION_TOLERANCE = 1e-2
UNKNOWN_CELL, MAX_CELL = -1, 100  # nav_msgs/OccupancyGrid: -1 unknown, 0..100 occupancy %


def fail(topic: str, problem: str) -> SlamOutputError:
    return SlamOutputError(f"the SLAM's {topic}: {problem}")


def check_pose(
    topic: str,
    field: str,
    x: float,
    y: float,
    q: tuple[float, float, float, float],
    frame: str | None = None,
    wrong_frames: Collection[str] = (),
    parts: tuple[str, str] = ("position", "orientation"),
) -> None:
    """A planar pose as it came (position x, y; quaternion q = qx, qy, qz, qw) and its frame:
    finite, a unit quaternion, and not in a frame that cannot be the map's (the odometry or
    base frame: an echo of the player's odometry is not an estimate)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        bad = "x" if not math.isfinite(x) else "y"
        raise fail(topic, f"{field}.{parts[0]}.{bad} is {x if bad == 'x' else y!r}")
    n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    if not abs(n2 - 1.0) <= QUATERNION_TOLERANCE:  # also NaN
        raise fail(
            topic,
            f"{field}.{parts[1]} ({q[0]:g}, {q[1]:g}, {q[2]:g}, {q[3]:g}) is not a unit quaternion",
        )
    if frame is not None and frame.lstrip("/") in wrong_frames:
        raise fail(topic, f"{field} frame_id is {frame!r}, not the map frame")


def check_grid(
    topic: str,
    width: int,
    height: int,
    cells: int,
    resolution: float,
    origin: tuple[float, float, tuple[float, float, float, float]],
    max_cells: int | None,
) -> None:
    """An OccupancyGrid's header, before its data is used (cells: the length of its data)."""
    if max_cells is not None and max(cells, width * height) > max_cells:
        raise fail(
            topic,
            f"the map is {width} x {height} = {width * height} cells ({cells} in data), beyond"
            f" limits.max_map_mb ({max_cells / 1e6:g} MB: a cell is a byte)",
        )
    if width * height != cells:
        raise fail(
            topic,
            f"data has {cells} cells, info.width x info.height = {width} x {height}"
            f" = {width * height}",
        )
    if not (math.isfinite(resolution) and resolution > 0):
        raise fail(topic, f"info.resolution is {resolution!r} (metres per cell: must be > 0)")
    check_pose(topic, "info.origin", origin[0], origin[1], origin[2])


def check_cells(topic: str, data: np.ndarray) -> None:
    """Every cell -1 (unknown) or 0..100 (two vectorised passes over int8 cells)."""
    if data.size == 0:
        return
    low, high = int(data.min()), int(data.max())
    if low < UNKNOWN_CELL or high > MAX_CELL:
        bad = low if low < UNKNOWN_CELL else high
        raise fail(topic, f"data holds {bad} (a cell is -1 unknown or 0..100)")


COUNT_KEYS = ("scans_received", "odom_received")


def check_input_counts(topic: str, counts: Any) -> SlamInput:
    """A built-in SLAM's counts of what it received (JSON text already parsed)."""
    if not isinstance(counts, dict):
        raise fail(topic, "not a JSON object of counts")
    for key in COUNT_KEYS:
        v = counts.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise fail(topic, f"{key} is {v!r}, not a count")
    return cast(SlamInput, counts)
