"""A trajectory that grows one pose at a time (the recorder's and the evaluator's live poses).

Columns of C doubles (array('d')), not lists of floats and (x, y) tuples: a pose costs 32 bytes
rather than ~180 (measured: 178 B a pose in the lists), which is what a multi-hour run adds to
the recorder's memory, and turning it into a Trajectory is a buffer copy, not a walk over
Python objects.
"""

from __future__ import annotations

from array import array

import numpy as np

from slam_bench.core.types import Trajectory

__all__ = ["PoseLog"]


class PoseLog:
    """Stamps (s), x, y (m) and yaw (rad) in arrival order."""

    __slots__ = ("_stamp", "_x", "_y", "_yaw")

    def __init__(self) -> None:
        self._stamp, self._x, self._y, self._yaw = array("d"), array("d"), array("d"), array("d")

    def append(self, stamp: float, x: float, y: float, yaw: float) -> None:
        self._stamp.append(stamp)
        self._x.append(x)
        self._y.append(y)
        self._yaw.append(yaw)

    def __len__(self) -> int:
        return len(self._stamp)

    @property
    def last_stamp(self) -> float | None:
        return self._stamp[-1] if self._stamp else None

    def trajectory(self) -> Trajectory:
        """A copy of the poses so far (later appends do not change it)."""
        xy = np.column_stack([np.frombuffer(self._x), np.frombuffer(self._y)])
        return Trajectory(np.array(self._stamp), xy, np.array(self._yaw))
