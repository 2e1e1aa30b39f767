"""Occupancy grid as ROS publishes it, as a plain array (nav_msgs/OccupancyGrid semantics).

`data[row, col]`: row 0 is the lowest y (ROS order, not image order); -1 = unknown,
0..100 = occupancy probability in percent. `origin` is the world pose of the corner of cell
(0, 0). Conversion to images (PGM, top row = highest y) happens in metrics/map I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class OccupancyGrid:
    data: np.ndarray  # int8 (height, width)
    resolution: float  # metres per cell
    origin_x: float = 0.0
    origin_y: float = 0.0
    origin_yaw: float = 0.0
    stamp: float = 0.0

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    def probabilities(self) -> np.ndarray:
        """float32 occupancy in [0, 1], NaN where unknown."""
        p = self.data.astype(np.float32) / 100.0
        p[self.data < 0] = np.nan
        return p
