"""Proportion of occupied cells (docs/metrics.md §2.1): threshold at the mean cell value.

Computed from a 101-bin histogram of the percent values, so a 4000x4000 map costs one
histogram pass. Values are compared in integer percent: t = mean percent, a cell is free when its
percent is strictly below t.

The headline (`occupied_proportion`) is over the known cells, the occupied and the free: the
unknown cells around a map are canvas, and each SLAM sizes its canvas its own way, so counting
them as free would rank the canvases. The paper's reading, every cell of the image with unknown
as free, is kept beside it as `occupied_proportion_all_cells`.
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from slam_bench.core.occupancy import OccupancyGrid
from slam_bench.metrics.maps.params import OccupiedParams, resolve
from slam_bench.protocol import OCCUPIED_ALL_CELLS


def occupancy_histogram(grid: OccupancyGrid) -> tuple[np.ndarray, int]:
    """(count of cells at each percent 0..100, count of unknown cells); out-of-range = unknown."""
    cells = np.ascontiguousarray(grid.data, dtype=np.int8).view(np.uint8)
    counts = np.zeros(256, dtype=np.int64)
    step = max(1, (1 << 23) // max(cells.shape[1], 1))  # float32 bins are exact below 2**24
    for r in range(0, cells.shape[0], step):
        block = np.ascontiguousarray(cells[r : r + step])
        counts += np.rint(cv2.calcHist([block], [0], None, [256], [0, 256]).ravel()).astype(
            np.int64
        )
    return counts[:101], int(counts[101:].sum())


def occupied_proportion(
    grid: OccupancyGrid,
    params: OccupiedParams | dict | None = None,
    notes: list[str] | None = None,
    *,
    histogram: tuple[np.ndarray, int] | None = None,
    name: str = "occupied_proportion",
) -> float:
    """Occupied cells / counted cells, cells >= mean occupied. Higher = blurrier or doubled
    walls. Counted: the known cells, and the unknown too with `include_unknown`.
    `histogram`: the grid's occupancy_histogram, when the caller has it already."""
    p = resolve(OccupiedParams, params, "occupied_proportion")
    notes = notes if notes is not None else []
    known, n_unknown = histogram if histogram is not None else occupancy_histogram(grid)
    levels = np.arange(101, dtype=np.float64)
    n_known = int(known.sum())
    n = n_known + (n_unknown if p.include_unknown else 0)
    if n == 0:
        what = "the map has no cell" if p.include_unknown else "the map has no known cell"
        notes.append(f"{name}: {what}: reported 0")
        return 0.0
    unknown_pct = 100.0 * p.unknown_as
    total = float(levels @ known) + (unknown_pct * n_unknown if p.include_unknown else 0.0)
    t = total / n
    occupied = int(known[levels >= t].sum())
    if p.include_unknown and unknown_pct >= t:
        occupied += n_unknown
    lo = levels[known > 0].min() if n_known else unknown_pct
    hi = levels[known > 0].max() if n_known else unknown_pct
    if p.include_unknown and n_unknown:
        lo, hi = min(lo, unknown_pct), max(hi, unknown_pct)
    if lo == hi:  # one value everywhere: the mean separates nothing
        occupied = n if lo > 50.0 else 0
        notes.append(
            f"{name}: every cell has the same value ({lo / 100:.2f}), so"
            f" the mean threshold is degenerate; reported {occupied / n:g}"
        )
    return occupied / n


def occupied_proportion_all_cells(
    grid: OccupancyGrid,
    params: OccupiedParams | dict | None = None,
    notes: list[str] | None = None,
    *,
    histogram: tuple[np.ndarray, int] | None = None,
) -> float:
    """The paper's variant: over every cell of the map, unknown ones as `unknown_as`."""
    p = replace(resolve(OccupiedParams, params, "occupied_proportion"), include_unknown=True)
    return occupied_proportion(grid, p, notes, histogram=histogram, name=OCCUPIED_ALL_CELLS)
