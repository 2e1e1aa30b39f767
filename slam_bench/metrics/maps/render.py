"""Occupancy grid -> greyscale picture for reports and the map-evolution GIF.

Free is white and the more likely occupied the darker (grey = rint(255 * (1 - p))). Unknown is
white by default (docs/metrics.md §2): a map that lost data or grew artefacts shows against white,
where map_saver's mid-grey would hide it. The top row is the highest y (image order).
"""

from __future__ import annotations

import cv2
import numpy as np

from slam_bench.core.occupancy import OccupancyGrid

UNKNOWN_GREY = 205  # used when unknown_white is False (map_saver's grey)


def _lut(unknown_grey: int) -> np.ndarray:
    lut = np.full(256, unknown_grey, dtype=np.uint8)  # -1 and values outside 0..100
    lut[:101] = np.rint(255.0 * (1.0 - np.arange(101) / 100.0)).astype(np.uint8)
    return lut


_WHITE_LUT = _lut(255)
_GREY_LUT = _lut(UNKNOWN_GREY)


def map_image(grid: OccupancyGrid, unknown_white: bool = True) -> np.ndarray:
    """uint8 (height, width) image, top row = highest y."""
    return flipped_lut(
        np.asarray(grid.data, dtype=np.int8), _WHITE_LUT if unknown_white else _GREY_LUT
    )


def flipped_lut(data: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """lut[cell] for every cell of a 2-D int8 grid (indexed by its uint8 view), rows flipped
    (image order). OpenCV's LUT, then its flip in place: numpy's fancy indexing of a reversed
    view took ~100 ms of CPU on a 4,871 x 4,008 map, once per map update in the recorder; this
    takes ~20 ms, and, flipping in place, needs no more memory than the image itself (a flip
    into a new array would hold a second copy of the map at the recorder's peak)."""
    cells = data.view(np.uint8)
    if cells.size == 0:
        return lut[cells[::-1]]
    image = cv2.LUT(cells, lut)
    cv2.flip(image, 0, image)
    return image
