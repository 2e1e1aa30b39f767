"""One pass over a map for what every metric asks first: the count of cells at each percent
(and the unknown ones), the bounding box of the known cells (the enclosed areas' crop) and that
of the cells with some freeness (the corners' crop).

Why one compiled pass: each of these was its own pass over the map (cv2.calcHist, and a
cv2.LUT + cv2.boundingRect for each box, plus a final `any()`), four to five reads of every
cell; on a 20,000 x 20,000 map they took ~2.5 s of the metrics' 16 s. The kernel
(map_kernels.summary_rows) finds a row's known span by scanning in from both ends, counts the
cells outside it as unknown and only the span value by value, by runs, since a map row is long
runs of one value (1.7-2 ns a cell on the benchmark maps, against 3.1 with four interleaved
counters per value and 3 for calcHist). Rows are split between one thread a core.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps.kernels import kernels
from slam_bench.metrics.maps.parallel import MAX_THREADS, in_parts

__all__ = ["MapSummary", "map_summary"]

PARALLEL_MIN_CELLS = 2_000_000  # smaller maps take one thread (a thread costs ~0.1 ms)

Box = tuple[int, int, int, int]  # x, y, width, height as cv2.boundingRect; (0, 0, 0, 0): none


@dataclass(frozen=True)
class MapSummary:
    histogram: tuple[np.ndarray, int]  # cells at each percent 0..100, unknown cells (> 100)
    known_box: Box  # cells of 0..100 percent
    free_box: Box  # cells below 100 percent (some freeness)

    @property
    def all_free(self) -> bool:
        """The map has cells, and every one is known and 0 percent (free)."""
        known, unknown = self.histogram
        return unknown == 0 and int(known[0]) == int(known.sum()) > 0


def _box(x0: int, y0: int, x1: int, y1: int) -> Box:
    return (0, 0, 0, 0) if x1 < 0 else (int(x0), int(y0), int(x1 - x0 + 1), int(y1 - y0 + 1))


def map_summary(grid: OccupancyGrid) -> MapSummary:
    """The histogram and the two boxes of `grid`, in one pass over its cells."""
    cells = np.ascontiguousarray(grid.data, dtype=np.int8).view(np.uint8)
    if cells.ndim != 2:
        cells = cells.reshape(0, 0)
    run = kernels().summary_rows
    results = in_parts(
        lambda a, b: run(cells, a, b),
        cells.shape[0],
        1 if cells.size < PARALLEL_MIN_CELLS else MAX_THREADS,
    )
    counts = np.sum([r[:102] for r in results], axis=0)  # percent 0..100, then unknown
    boxes = np.array([r[256:] for r in results])
    lo, hi = boxes.min(axis=0), boxes.max(axis=0)
    return MapSummary(
        histogram=(counts[:101].astype(np.int64), int(counts[101])),
        known_box=_box(lo[0], lo[1], hi[2], hi[3]),
        free_box=_box(lo[4], lo[5], hi[6], hi[7]),
    )
