"""The one structure every input format is converted to (docs/inputs.md §1).

A sequence streams: `scans()` and `odometry()` are re-iterable generators so a 10-minute
MIT Stata bag (24k scans × 1,040 beams) never sits in memory whole. Stamps are float seconds
on the sequence's own clock. Order is the file's order (log order), which is not always time
order (intel-raw-part); consumers that need time order sort explicitly.

Range convention: `ranges` holds the raw readings in metres (float32). A reading is a valid
return iff it is finite and range_min <= r < range_max; anything else (inf, nan, 0, >= max) is
"no return". Readers set range_max so that this rule matches the sensor (e.g. CARMEN 81.83).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Pose2D:
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class LaserScan:
    stamp: float
    ranges: np.ndarray  # float32, shape (n,)
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    frame_id: str = "laser"

    @property
    def angle_max(self) -> float:
        return self.angle_min + self.angle_increment * (len(self.ranges) - 1)

    def angles(self) -> np.ndarray:
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    def valid_mask(self) -> np.ndarray:
        r = self.ranges
        return np.isfinite(r) & (r >= self.range_min) & (r < self.range_max)


@dataclass(frozen=True)
class OdomSample:
    """Pose of the base frame in the odometry frame at `stamp`."""

    stamp: float
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Relation:
    """Kümmerle et al. 2009: pose at t2 expressed in the frame of the pose at t1."""

    t1: float
    t2: float
    x: float
    y: float
    yaw: float


@dataclass
class Trajectory:
    """Planar trajectory as plain arrays (the metrics work on these, like evo's core)."""

    stamps: np.ndarray  # (n,) float64 seconds
    xy: np.ndarray  # (n, 2) float64 metres
    yaw: np.ndarray  # (n,) float64 radians

    def __post_init__(self) -> None:
        self.stamps = np.asarray(self.stamps, dtype=np.float64).reshape(-1)
        self.xy = np.asarray(self.xy, dtype=np.float64).reshape(-1, 2)
        self.yaw = np.asarray(self.yaw, dtype=np.float64).reshape(-1)
        if not (len(self.stamps) == len(self.xy) == len(self.yaw)):
            raise ValueError("Trajectory: stamps, xy and yaw must have the same length")

    def __len__(self) -> int:
        return len(self.stamps)

    def sorted_by_time(self) -> Trajectory:
        """Time order with duplicate stamps removed (last wins): what interpolation needs."""
        if np.all(self.stamps[1:] > self.stamps[:-1]):  # already so (the usual case): no copy
            return Trajectory(self.stamps, self.xy, self.yaw)
        order = np.argsort(self.stamps, kind="stable")
        s = self.stamps[order]
        keep = np.ones(len(s), dtype=bool)
        keep[:-1] = s[1:] != s[:-1]
        idx = order[keep]
        return Trajectory(self.stamps[idx], self.xy[idx], self.yaw[idx])


@dataclass(frozen=True)
class SourceFile:
    path: str
    sha256: str


@dataclass
class SequenceMeta:
    name: str
    format: str  # "ros1bag" | "ros2bag" | "carmen" | "synthetic" | ...
    sources: list[SourceFile] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # quirks the reader handled, for the report
    floorplan: Path | None = None  # ground-truth floor plan map YAML, where one exists


class Sequence:
    """A laser sequence: re-iterable streams plus optional reference data.

    `scans` / `odometry` are factories so each call starts a fresh pass over the file.
    `laser_pose` is the static pose of the laser in the base frame.
    """

    def __init__(
        self,
        meta: SequenceMeta,
        scans: Callable[[], Iterator[LaserScan]],
        odometry: Callable[[], Iterator[OdomSample]],
        reference: Trajectory | None = None,
        relations: list[Relation] | None = None,
        laser_pose: Pose2D = Pose2D(0.0, 0.0, 0.0),
        events: Callable[[], Iterator[LaserScan | OdomSample]] | None = None,
    ) -> None:
        self.meta = meta
        self._scans = scans
        self._odometry = odometry
        self._events = events
        self.reference = reference
        self.relations = relations
        self.laser_pose = laser_pose

    def scans(self) -> Iterator[LaserScan]:
        return self._scans()

    def odometry(self) -> Iterator[OdomSample]:
        return self._odometry()

    def events(self) -> Iterator[LaserScan | OdomSample]:
        """Scans and odometry interleaved in log order (the order a player replays them)."""
        if self._events is not None:
            return self._events()
        return _merge_by_stamp(self._scans(), self._odometry())


def _merge_by_stamp(
    scans: Iterator[LaserScan], odom: Iterator[OdomSample]
) -> Iterator[LaserScan | OdomSample]:
    """Merge two streams, each in its own order, by stamp; odometry first on ties."""
    import heapq

    keyed_odom: Iterator[tuple[float, int, int, LaserScan | OdomSample]] = (
        (o.stamp, 0, i, o) for i, o in enumerate(odom)
    )
    keyed_scans: Iterator[tuple[float, int, int, LaserScan | OdomSample]] = (
        (s.stamp, 1, i, s) for i, s in enumerate(scans)
    )
    for _, _, _, item in heapq.merge(keyed_odom, keyed_scans, key=lambda k: (k[0], k[1], k[2])):
        yield item
